"""The focused map is exactly {o in world model : IsLocal(o, state)}.

Hypothesis drives random sequences of world-model writes and robot-state
changes (moves, turns, clock advances, partner and behaviour changes) and
checks, after every step, that the incremental focuser, the full-pass
focuser and the brute-force scalar oracle agree, for focus on at several
strengths and for focus off. Every test runs for the reference
:class:`~mapfocus.focus.focuser.MapFocuser` and for the fast
:class:`~mapfocus.focus.small.FastMapFocuser`.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.metrics import (
    AddressedToMe,
    All,
    AnyOf,
    BehaviourIn,
    ConcernsPartner,
    ConcernsWithin,
    EverywhereMetric,
    FieldOfView,
    HeldItem,
    Not,
    Radius,
    Ttl,
)
from mapfocus.focus.small import FastMapFocuser
from mapfocus.model.modeler import Delete, Upsert, WorldModeler
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.testing import brute_force_focus

CONFIG = FocusConfig(
    {
        "item": AnyOf([All([Radius(1.5, dims=2), Ttl(4.0)]), HeldItem()]),
        "robot": FieldOfView(120.0, 3.0),
        "obstacle": All([Radius(2.0), Not(BehaviourIn(["wander"]))]),
        "home": Not(Radius(0.5)),
        "communication": All([EverywhereMetric(), Ttl(3.0)]),
        "intention": AnyOf(
            [AddressedToMe(broadcast=False), ConcernsWithin(2.0), ConcernsPartner()]
        ),
    }
)
IDS = [f"o{i}" for i in range(12)] + ["r2", "r3"]
coord = st.floats(-6, 6, allow_nan=False).map(lambda v: round(v, 2))
point = st.builds(Point, coord, coord, st.sampled_from([0.0, 0.0, 1.0]))
who = st.sampled_from([None, "*", "r1", "r2", "r3", "o1", "o2"])


@st.composite
def world_object(draw: Any, t: float) -> WorldObject:
    oid = draw(st.sampled_from(IDS))
    otype = draw(st.sampled_from(["item", "robot", "obstacle", "home", "communication",
                                  "intention"]))
    loc = EVERYWHERE if otype == "communication" else draw(st.one_of(point, st.just(EVERYWHERE)))
    attrs = {}
    if otype in ("communication", "intention"):
        attrs = {"addressee": draw(who), "concerns": draw(who), "sender": draw(who)}
    ts = t - draw(st.sampled_from([0.0, 1.0, 3.0, 3.5, 4.0, 6.0]))
    return WorldObject(oid, otype, loc, attrs, timestamp=ts)


step = st.one_of(
    st.tuples(st.just("put"), st.integers(1, 3)),
    st.tuples(st.just("delete"), st.sampled_from(IDS)),
    st.tuples(st.just("move"), point),
    st.tuples(st.just("turn"), st.floats(-math.pi, math.pi)),
    st.tuples(st.just("time"), st.sampled_from([0.5, 1.0, 2.5])),
    st.tuples(st.just("partner"), who),
    st.tuples(st.just("behaviour"), st.sampled_from([None, "wander", "go_home"])),
    st.tuples(st.just("hold"), st.sampled_from([None, "o1", "o2"])),
)


def _check(wm: WorldModeler, focusers: list[MapFocuser], cfg: FocusConfig,
           state: RobotState) -> None:
    snap = wm.view.snapshot()
    expected = brute_force_focus(snap, cfg, state)
    for f in focusers:
        f.refocus(state)
        got = f.focused_map.snapshot()
        assert set(got) == expected, (f.incremental, sorted(set(got) ^ expected))
        for oid in got:  # the focused map holds the current values, not stale ones
            assert got[oid] == snap[oid]
    if cfg.off:
        assert expected == set(snap)


FOCUSERS = pytest.mark.parametrize("focuser", [MapFocuser, FastMapFocuser],
                                   ids=["reference", "fast"])


@FOCUSERS
@settings(max_examples=200)
@given(
    data=st.data(),
    steps=st.lists(step, min_size=1, max_size=25),
    strength=st.sampled_from([1.0, 1.0, 0.7, 0.3, 0.0]),
    enabled=st.sampled_from([True, True, True, False]),
)
def test_focused_map_equals_brute_force(focuser: type[MapFocuser], data: Any,
                                        steps: list[tuple[str, Any]], strength: float,
                                        enabled: bool) -> None:
    cfg = CONFIG.with_strength(strength)
    cfg = cfg if enabled else cfg.switched_off()
    wm = WorldModeler()
    state = RobotState("r1", Point(0.0, 0.0), heading=0.0, time=10.0)
    focusers = [focuser(wm.view, cfg, state, incremental=inc) for inc in (True, False)]
    for kind, arg in steps:
        if kind == "put":
            wm.apply([Upsert(data.draw(world_object(state.time))) for _ in range(arg)])
        elif kind == "delete":
            wm.apply([Delete(arg, missing_ok=True)])
        elif kind == "move":
            state = state.moved_to(arg)
        elif kind == "turn":
            state = state.turned(arg)
        elif kind == "time":
            state = state.advanced(state.time + arg)
        elif kind == "partner":
            state = state.with_partner(arg)
        elif kind == "behaviour":
            state = state.running(arg)
        else:
            state = state.holding(arg)
        _check(wm, focusers, cfg, state)


@FOCUSERS
@given(
    objs=st.lists(st.builds(lambda i, p: WorldObject(f"e{i}", "communication", p),
                            st.integers(0, 50), st.one_of(point, st.just(EVERYWHERE))),
                  max_size=20),
    metric=st.sampled_from(["everywhere", "radius", "ttl"]),
)
def test_everywhere_objects_local_exactly_by_their_metric(focuser: type[MapFocuser],
                                                           objs: list[WorldObject],
                                                           metric: str) -> None:
    m = {"everywhere": EverywhereMetric(), "radius": Radius(1e9), "ttl": Ttl(1.0)}[metric]
    wm = WorldModeler()
    wm.apply([Upsert(o) for o in objs])
    state = RobotState("r1", Point(0, 0), time=0.5)
    f = focuser(wm.view, FocusConfig({"communication": m}), state)
    f.refocus()
    snap = wm.view.snapshot()
    ew = {oid for oid, o in snap.items() if o.location is EVERYWHERE}
    got = f.focused_map.ids()
    if metric == "radius":  # never near by distance, whatever the radius
        assert not (got & ew)
    else:
        assert ew <= got
