"""The fast Map Focuser changes nothing: a differential test against the reference.

:class:`~mapfocus.focus.small.FastMapFocuser` and the reference
:class:`~mapfocus.focus.focuser.MapFocuser` read the same world model, in the
same process; hypothesis drives random configurations (every shipped metric
kind, ``all``/``any``/``not``, user metrics judged by ``local`` and a user
subclass with a ``mask`` of its own, focus off, strength below 1, exempt
types) through random sequences of writes (inserts, updates, deletes, an id
changing type, an identical rewrite), moves, turns, clock steps, partner,
held-item and behaviour changes, and incremental, full and periodic passes.
After every pass the two focused maps are equal as ordered lists of
``(id, object)`` (the same objects, not equal copies), the listeners heard
the same events in the same order, and the passes report the same counts.
The switch-over to the numpy path is exercised by shrinking
:data:`~mapfocus.focus.small.SMALL_TABLE` (a table that grows past it stays
there: its rows are never given back) and by swapping the focus in force
between metrics the fast path compiles and one it does not (both ways).
Targeted cases show that each thing a metric reads of the state or of the
model is noticed (each fails if the fast path forgets it).

The compiled metrics are also checked against the vectorised masks on
adversarial floats (boundary distances, signed zeros, subnormals, large
coordinates), and a whole foraging run gives the same trace with either
focuser (``slow``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mapfocus.focus import small
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import FocusStats, MapFocuser
from mapfocus.focus.metrics import (
    NO_CONTEXT,
    AddressedToMe,
    All,
    Always,
    AnyOf,
    BehaviourIn,
    ConcernsPartner,
    ConcernsWithin,
    EverywhereMetric,
    FieldOfView,
    FunctionMetric,
    HeldItem,
    Metric,
    Not,
    Radius,
    Ttl,
)
from mapfocus.focus.small import FastMapFocuser, compile_metric
from mapfocus.model.focusedmap import FocusEvent
from mapfocus.model.modeler import Delete, Upsert, WorldModeler
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldmodel import Batch
from mapfocus.model.worldobject import WorldObject

TYPES = ["item", "robot", "obstacle", "home", "communication", "intention"]
IDS = [f"o{i}" for i in range(10)] + ["r2", "r3"]
WHO = [None, "*", "all", "r1", "r2", "r3", "o1", "o2"]
# Coordinates that land on distances and cell edges exactly, signed zeros, ints.
COORD = st.one_of(st.sampled_from([-3, -2.5, -2.0, -1.5, -1, -0.5, -0.0, 0, 0.0, 0.5, 1, 1.5,
                                   2, 2.5, 3, 4]),
                  st.floats(-6, 6, allow_nan=False).map(lambda v: round(v, 2)))


class Band(Radius):
    """A user subclass with a mask of its own: only the numpy path may judge it."""

    def mask(self, batch: Any, state: RobotState, ctx: Any) -> Any:
        return super().mask(batch, state, ctx) & (batch.x >= state.pose.x - 1.0)

    def local(self, obj: WorldObject, state: RobotState, ctx: Any) -> bool:
        raise AssertionError("the reference judges Band by its mask")


def _north(obj: WorldObject, state: RobotState, ctx: Any, *, margin: float) -> bool:
    loc = obj.location
    return loc is not EVERYWHERE and loc.y >= state.pose.y + margin  # type: ignore[union-attr]


def _leaf(draw: Any) -> Metric:
    kind = draw(st.sampled_from(["radius", "radius3", "fov", "everywhere", "ttl", "addressed",
                                 "concerns", "partner", "held", "behaviour", "always", "user",
                                 "band"]))
    r = draw(st.sampled_from([0.5, 1.0, 1.5, 2.0, 2.5, 5.0]))
    if kind == "radius":
        return Radius(r, dims=2)
    if kind == "radius3":
        return Radius(r, dims=3)
    if kind == "fov":
        return FieldOfView(draw(st.sampled_from([60.0, 90.0, 180.0, 360.0])), r)
    if kind == "everywhere":
        return EverywhereMetric()
    if kind == "ttl":
        return Ttl(draw(st.sampled_from([1.0, 3.0, 4.0])))
    if kind == "addressed":
        return AddressedToMe(broadcast=draw(st.booleans()))
    if kind == "concerns":
        return ConcernsWithin(r, dims=draw(st.sampled_from([2, 3])))
    if kind == "partner":
        return ConcernsPartner()
    if kind == "held":
        return HeldItem()
    if kind == "behaviour":
        return BehaviourIn(["wander"])
    if kind == "always":
        return Always()
    if kind == "user":  # a function metric, with a bound or none
        bound = draw(st.sampled_from([None, 100.0, 0.5]))  # 0.5: a bound that lies
        return FunctionMetric(_north, bound, {"margin": draw(st.sampled_from([-1.0, 0.5]))})
    return Band(r)


@st.composite
def metric(draw: Any, depth: int = 2) -> Metric:
    if depth == 0 or draw(st.integers(0, 2)) == 0:
        return _leaf(draw)
    combo = draw(st.sampled_from(["all", "any", "not"]))
    if combo == "not":
        return Not(draw(metric(depth - 1)))
    kids = draw(st.lists(metric(depth - 1), min_size=1, max_size=3))
    return All(kids) if combo == "all" else AnyOf(kids)


@st.composite
def config(draw: Any) -> FocusConfig:
    metrics = {t: draw(metric()) for t in TYPES[: draw(st.integers(3, len(TYPES)))]}
    cfg = FocusConfig(metrics, default=draw(metric()))
    strength = draw(st.sampled_from([1.0, 1.0, 1.0, 0.7, 0.3, 0.0]))
    if strength != 1.0:
        cfg = cfg.with_strength(strength)
    if draw(st.integers(0, 5)) == 0:
        cfg = cfg.switched_off()
    exempt = draw(st.lists(st.sampled_from(TYPES), max_size=2, unique=True))
    return cfg.exempting(frozenset(exempt)) if exempt else cfg


@st.composite
def world_object(draw: Any, t: float) -> WorldObject:
    otype = draw(st.sampled_from(TYPES))
    loc = EVERYWHERE if draw(st.integers(0, 4)) == 0 else Point(
        draw(COORD), draw(COORD), draw(st.sampled_from([0.0, 0.0, 1.0, -0.0])))
    attrs = {a: draw(st.sampled_from(WHO)) for a in ("addressee", "concerns", "sender")}
    ts = t - draw(st.sampled_from([0.0, 1.0, 3.0, 3.5, 4.0, 6.0]))
    return WorldObject(draw(st.sampled_from(IDS)), otype, loc, attrs, timestamp=ts)


STEP = st.one_of(
    st.tuples(st.just("put"), st.integers(1, 4)),
    st.tuples(st.just("put"), st.integers(1, 4)),
    st.tuples(st.just("delete"), st.sampled_from(IDS)),
    st.tuples(st.just("same"), st.sampled_from(IDS)),  # rewrite the identical object
    st.tuples(st.just("move"), st.tuples(COORD, COORD, st.sampled_from([0.0, 1.0]))),
    st.tuples(st.just("turn"), st.sampled_from([0.0, -0.0, 0.5, math.pi, -math.pi, 2.0])),
    st.tuples(st.just("time"), st.sampled_from([0.0, 0.5, 1.0, 2.5])),
    st.tuples(st.just("partner"), st.sampled_from(WHO)),
    st.tuples(st.just("behaviour"), st.sampled_from([None, "wander", "go_home"])),
    st.tuples(st.just("hold"), st.sampled_from([None, "o1", "o2", "r2"])),
    st.tuples(st.just("nothing"), st.none()),
)
PASS = st.sampled_from(["refocus", "refocus", "refocus", "full", "step"])


def _events(fm: Any) -> list[FocusEvent]:
    got: list[FocusEvent] = []
    fm.subscribe(got.append)
    return got


def _same_events(fast: list[FocusEvent], ref: list[FocusEvent]) -> None:
    assert [(e.kind, e.obj.id) for e in fast] == [(e.kind, e.obj.id) for e in ref]
    assert all(a.obj is b.obj and a.version == b.version for a, b in zip(fast, ref, strict=True))


def _same_stats(a: FocusStats | None, b: FocusStats | None) -> None:
    if a is None or b is None:
        assert a is b
        return
    assert (a.version, a.inserted, a.updated, a.deleted, a.full) == (
        b.version, b.inserted, b.updated, b.deleted, b.full)


@contextmanager
def _small_table(n: int) -> Iterator[None]:
    before = small.SMALL_TABLE
    small.SMALL_TABLE = n
    try:
        yield
    finally:
        small.SMALL_TABLE = before


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.data_too_large])
@given(data=st.data(), cfg=config(), first=st.integers(4, 16),
       steps=st.lists(st.tuples(STEP, PASS), min_size=8, max_size=40),
       threshold=st.sampled_from([small.SMALL_TABLE, 2, 4]), incremental=st.booleans())
def test_fast_focuser_equals_the_reference_pass_by_pass(
        data: Any, cfg: FocusConfig, first: int, steps: list[tuple[tuple[str, Any], str]],
        threshold: int, incremental: bool) -> None:
    wm = WorldModeler()
    state = RobotState("r1", Point(0.0, 0.0), heading=0.0, time=10.0)
    wm.apply([Upsert(data.draw(world_object(state.time))) for _ in range(first)])
    ref = MapFocuser(wm.view, cfg, state, incremental=incremental)
    fast = FastMapFocuser(wm.view, cfg, state, incremental=incremental)
    ref_events, fast_events = _events(ref.focused_map), _events(fast.focused_map)
    with _small_table(threshold):
        for (kind, arg), how in steps:
            if kind == "put":
                wm.apply([Upsert(data.draw(world_object(state.time))) for _ in range(arg)])
            elif kind == "delete":
                wm.apply([Delete(arg, missing_ok=True)])
            elif kind == "same" and arg in wm.view:
                obj = wm.view.get(arg)
                assert obj is not None
                wm.apply([Upsert(obj)])
            elif kind == "move":
                state = state.moved_to(Point(*arg))
            elif kind == "turn":
                state = state.turned(arg)
            elif kind == "time":
                state = state.advanced(state.time + arg)
            elif kind == "partner":
                state = state.with_partner(arg)
            elif kind == "behaviour":
                state = state.running(arg)
            elif kind == "hold":
                state = state.holding(arg)
            if how == "step":  # as a runtime runs it: the state's time is the clock's
                ref._state = fast._state = state.advanced(state.time - 1.0)
                ref.step(state.time)
                fast.step(state.time)
                got, want = None, None
            elif how == "full":
                got, want = fast.full_pass(state), ref.full_pass(state)
            else:
                got, want = fast.refocus(state), ref.refocus(state)
            _same_stats(got, want)
            assert [(o.id, o) for o in fast.focused_map] == [(o.id, o) for o in ref.focused_map]
            assert all(a is b for a, b in zip(fast.focused_map, ref.focused_map, strict=True))
            _same_events(fast_events, ref_events)


def _lying(obj: WorldObject, state: RobotState, ctx: Any) -> bool:
    return True  # declared with a bound of 0.5 m: a user mistake the reference keeps


O1, O2 = Point(-0.0, 0.0), Point(3.0, 0.0)
_P0 = RobotState("r1", Point(0.0, 0.0), time=10.0)
# Each case: one thing the state or the model changes while no row of the table
# under test is rewritten -- what the fast path must notice to stay exact.
CASES: dict[str, tuple[FocusConfig, list[WorldObject], list[tuple[list[Any], RobotState]]]] = {
    # atan2(0, -0.0) = pi but atan2(0, 0.0) = 0: the pose's sign of zero matters.
    "fov-signed-zero": (
        FocusConfig({"item": FieldOfView(90.0, 2.0)}),
        [WorldObject("a", "item", O1)],
        [([], _P0), ([], _P0.moved_to(Point(-0.0, 0.0))), ([], _P0)]),
    # concerns_within looks the concerned object up: it moving changes locality.
    "concerns-target-moves": (
        FocusConfig({"intention": ConcernsWithin(1.0)}),
        [WorldObject("i", "intention", attributes={"concerns": "t"}),
         WorldObject("t", "item", O2)],
        [([], _P0), ([Upsert(WorldObject("t", "item", Point(0.5, 0.0)))], _P0),
         ([Delete("t")], _P0)]),
    "partner": (
        FocusConfig({"intention": ConcernsPartner()}),
        [WorldObject("i", "intention", attributes={"sender": "r2"})],
        [([], _P0), ([], _P0.with_partner("r2")), ([], _P0.with_partner("r3"))]),
    "held": (
        FocusConfig({"item": AnyOf([HeldItem(), Radius(0.1)])}),
        [WorldObject("a", "item", O2)],
        [([], _P0), ([], _P0.holding("a")), ([], _P0)]),
    "behaviour": (
        FocusConfig({"item": Not(BehaviourIn(["wander"]))}),
        [WorldObject("a", "item", O2)],
        [([], _P0), ([], _P0.running("wander")), ([], _P0.running("home"))]),
    "robot-id": (
        FocusConfig({"intention": AddressedToMe(broadcast=False)}),
        [WorldObject("i", "intention", attributes={"addressee": "r2"})],
        [([], _P0), ([], RobotState("r2", time=10.0))]),
    "ttl": (
        FocusConfig({"communication": All([EverywhereMetric(), Ttl(1.0)])}),
        [WorldObject("m", "communication", timestamp=10.0)],
        [([], _P0), ([], _P0.advanced(11.0)), ([], _P0.advanced(11.5))]),
    "heading": (
        FocusConfig({"item": FieldOfView(90.0, 5.0)}),
        [WorldObject("a", "item", O2)],
        [([], _P0), ([], _P0.turned(math.pi)), ([], _P0.turned(0.1))]),
    "radius-3d": (
        FocusConfig({"item": Radius(1.0, dims=3)}),
        [WorldObject("a", "item", Point(0.0, 0.0, 2.0))],
        [([], _P0), ([], _P0.moved_to(Point(0.0, 0.0, 1.5))), ([], _P0)]),
    # The incremental pass looks only in the grid cells near the robot, as the
    # reference does, even when a user metric's declared bound is wrong.
    "lying-bound": (
        FocusConfig({"item": FunctionMetric(_lying, 0.5, {})}),
        [WorldObject("a", "item", O2), WorldObject("b", "item", Point(0.2, 0.0))],
        [([], _P0), ([], _P0.moved_to(Point(2.9, 0.0))), ([], _P0)]),
}


@pytest.mark.parametrize("incremental", [True, False])
@pytest.mark.parametrize("case", sorted(CASES))
def test_what_the_metric_reads_is_noticed(case: str, incremental: bool) -> None:
    cfg, objs, script = CASES[case]
    wm = WorldModeler()
    wm.apply([Upsert(o) for o in objs])
    ref = MapFocuser(wm.view, cfg, _P0, incremental=incremental)
    fast = FastMapFocuser(wm.view, cfg, _P0, incremental=incremental)
    ref_events, fast_events = _events(ref.focused_map), _events(fast.focused_map)
    seen = set()
    for ops, state in script:
        wm.apply(ops)
        _same_stats(fast.refocus(state), ref.refocus(state))
        assert list(fast.focused_map) == list(ref.focused_map)
        seen.add(frozenset(ref.focused_map.ids()))
    _same_events(fast_events, ref_events)
    assert len(seen) > 1 or (case == "lying-bound" and not incremental)  # it did change


def test_nothing_changed_means_nothing_evaluated() -> None:
    """The skipping is real (the differential test shows it is exact): a pass
    over an unchanged model and state evaluates nothing; a clock step
    evaluates only the types whose metric reads the time; focus off evaluates
    only what was written."""
    wm = WorldModeler()
    wm.apply([Upsert(WorldObject(f"i{k}", "item", Point(k * 0.5, 0.0), timestamp=9.0))
              for k in range(8)] +
             [Upsert(WorldObject("m1", "communication", EVERYWHERE, timestamp=9.0)),
              Upsert(WorldObject("h", "home", Point(1.0, 1.0)))])
    cfg = FocusConfig({"item": Radius(2.0, dims=2), "communication": Ttl(3.0),
                       "home": EverywhereMetric()})
    state = RobotState("r1", Point(0.0, 0.0), time=10.0)
    fast = FastMapFocuser(wm.view, cfg, state)
    # the items in the grid cells around the robot (x < 3), the message, home
    assert fast.refocus().evaluated == 6 + 1 + 1
    assert fast.refocus().evaluated == 0
    assert fast.refocus(state.advanced(11.0)).evaluated == 1  # the message only
    assert fast.refocus(state.advanced(11.0).moved_to(Point(0.5, 0.0))).evaluated == 6
    off = FastMapFocuser(wm.view, cfg.switched_off(), state)
    assert off.refocus().evaluated == 10
    assert off.refocus(state.advanced(99.0).moved_to(Point(9.0, 9.0))).evaluated == 0
    wm.apply([Upsert(WorldObject("i3", "item", Point(7.0, 0.0)))])
    stats = off.refocus()
    assert (stats.evaluated, stats.updated) == (1, 1)


@pytest.mark.parametrize("how", ["grows", "metric-swaps"])
def test_a_table_crosses_between_the_two_paths(how: str) -> None:
    """A table goes to the numpy path when it grows past the switch-over (its
    rows are never given back, so it stays there), and between the paths
    whenever the focus in force changes between a metric the fast path
    compiles and one it does not; the copy of a table that was away is
    rebuilt, even when nothing was written in the pass that brings it back."""
    wm = WorldModeler()
    cfg = FocusConfig({"item": AnyOf([HeldItem(), All([Radius(1.5, dims=2), Ttl(5.0)])])})
    other = FocusConfig({"item": AnyOf([HeldItem(), All([Band(1.5), Ttl(5.0)])])})
    state = RobotState("r1", Point(0.0, 0.0), time=10.0, held_item="i0")
    ref, fast = MapFocuser(wm.view, cfg, state), FastMapFocuser(wm.view, cfg, state)
    ref_events, fast_events = _events(ref.focused_map), _events(fast.focused_map)
    rng = np.random.default_rng(5)
    with _small_table(6 if how == "grows" else small.SMALL_TABLE):
        for k in range(60):
            if how == "metric-swaps" and k % 3 == 0:
                ref.focus = fast.focus = other if k % 6 else cfg
            if k % 2:  # writes in every other pass only
                n = int(rng.integers(0, 12))
                ops: list[Any] = [Delete(f"i{j}", missing_ok=True) for j in range(12)]
                ops += [Upsert(WorldObject(f"i{j}", "item",
                                           Point(*rng.uniform(-2, 2, 2).tolist()),
                                           timestamp=float(rng.uniform(4, 10))))
                        for j in range(n)]
                wm.apply(ops[: 12 - n // 2])  # some deletes only, then everything
                wm.apply(ops)
            state = state.moved_to(Point(*rng.uniform(-1, 1, 2).tolist())).advanced(10 + k / 4)
            fast.refocus(state)
            ref.refocus(state)
            assert list(fast.focused_map) == list(ref.focused_map)
            _same_events(fast_events, ref_events)


# -- the compiled metrics against the vectorised masks, on adversarial floats ---------------
FLOAT = st.one_of(
    st.floats(-6, 6, allow_nan=False, allow_subnormal=True),
    st.floats(-1e6, 1e6, allow_nan=False, allow_subnormal=True),
    st.sampled_from([0.0, -0.0, 3.0, 4.0, -3.0, -4.0, 5.0, 1e-300, -1e-300, 5e-324, 0.1, 0.2,
                     0.30000000000000004, 1.5, 2.5]),
)


@settings(max_examples=300, deadline=None)
@given(pts=st.lists(st.tuples(FLOAT, FLOAT, FLOAT, FLOAT), min_size=1, max_size=20),
       everywhere=st.lists(st.booleans(), min_size=20, max_size=20),
       pose=st.tuples(FLOAT, FLOAT, FLOAT), heading=FLOAT, now=FLOAT,
       r=st.sampled_from([0.0, 5.0, 2.5, 0.1, 1e3, 1e-300]),
       angle=st.sampled_from([0.0, 1.0, 90.0, 120.0, 180.0, 359.0, 360.0]),
       kind=st.sampled_from(["radius2", "radius3", "radius1", "fov", "ttl", "any", "not",
                             "mixed"]))
def test_compiled_metrics_agree_with_the_masks_bit_for_bit(
        pts: list[tuple[float, float, float, float]], everywhere: list[bool],
        pose: tuple[float, float, float], heading: float, now: float, r: float, angle: float,
        kind: str) -> None:
    m: Metric = {"radius2": Radius(r, dims=2), "radius3": Radius(r, dims=3),
                 "radius1": Radius(r, dims=1),  # not a YAML value; mask: 2D unless 3
                 "fov": FieldOfView(angle, r), "ttl": Ttl(r),
                 "any": AnyOf([Ttl(r), Radius(r, dims=2)]),
                 "not": Not(FieldOfView(angle, r)),
                 "mixed": AnyOf([All([Radius(r, dims=3), Not(Ttl(r))]),
                                 All([FieldOfView(angle, r), Ttl(r * 2)])])}[kind]
    wm = WorldModeler()
    wm.apply([Upsert(WorldObject(f"o{k}", "thing",
                                 EVERYWHERE if everywhere[k] else Point(x, y, z), timestamp=ts))
              for k, (x, y, z, ts) in enumerate(pts)])
    state = RobotState("r1", Point(*pose), heading=heading, time=now)
    with wm.view.reading() as model:
        (table,) = model.tables()
        want = np.flatnonzero(m.mask(table.batch(), state, wm.view) & table.alive()).tolist()
        rows = small._Rows()
        rows.refresh(table, True, {})
        now_ = small._Now()
        now_.set(state, wm.view)
        f = compile_metric(m)
        assert f is not None
        alive = [r for r, o in enumerate(rows.objs) if o is not None]
        got = f.keep(alive, rows, now_)
        fused = f.fused()(alive, rows, now_)  # what the focuser runs
    assert got == want
    assert fused == want


@settings(max_examples=200, deadline=None)
@given(pts=st.lists(st.tuples(FLOAT, FLOAT, FLOAT, FLOAT), min_size=1, max_size=12),
       pose=st.tuples(FLOAT, FLOAT, FLOAT), now=FLOAT,
       r=st.sampled_from([0.0, 5.0, 2.5, 0.1, 1e3, 1e-300]))
def test_local_and_mask_agree_for_the_distance_and_time_metrics(
        pts: list[tuple[float, float, float, float]], pose: tuple[float, float, float],
        now: float, r: float) -> None:
    """For float coordinates the scalar ``local`` of the distance and time
    metrics makes the very operations of ``mask`` (``within`` compares squared
    distances), so either is the reference. The field of view is left out:
    its ``local`` uses ``math.atan2`` and its ``mask`` ``np.arctan2``, which
    may differ in the last bit, and the fast path follows the ``mask``."""
    objs = [WorldObject(f"o{k}", "thing", Point(x, y, z), timestamp=ts)
            for k, (x, y, z, ts) in enumerate(pts)]
    state = RobotState("r1", Point(*pose), time=now)
    batch = Batch.of(objs)
    for m in (Radius(r, dims=2), Radius(r, dims=3), Ttl(r), All([Radius(r), Ttl(r)]),
              AnyOf([HeldItem(), Radius(r, dims=2)])):
        assert [m.local(o, state, NO_CONTEXT) for o in objs] == m.mask(
            batch, state, NO_CONTEXT).tolist(), m


def test_only_known_masks_are_compiled() -> None:
    assert compile_metric(Band(1.0)) is None
    assert compile_metric(All([Radius(1.0), Not(Band(2.0))])) is None
    user = compile_metric(FunctionMetric(_north, None, {"margin": 0.0}))
    assert user is not None and user.volatile
    assert compile_metric(AnyOf([HeldItem(), All([Radius(2.5, dims=2), Ttl(30)])])) is not None


# -- a whole run ------------------------------------------------------------------------
@pytest.mark.parametrize("seconds", [15.0, pytest.param(60.0, marks=pytest.mark.slow)])
def test_a_whole_foraging_run_gives_the_same_trace(monkeypatch: pytest.MonkeyPatch,
                                                   seconds: float) -> None:
    """The shipped scenario (4 robots): the same trace SHA-256 with the fast
    focuser in every robot as with the reference one."""
    from mapfocus.lang.scenario import load_scenario
    from mapfocus.robot import team
    from mapfocus.sim.run import run_scenario

    scenario = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "foraging.yaml")

    def run(cls: type[MapFocuser]) -> str:
        # Whatever the engine's wiring, every robot gets a focuser of class ``cls``.
        monkeypatch.setattr(team, "MapFocuser", cls)
        for engine in getattr(team, "_FOCUSERS", {}):
            monkeypatch.setitem(team._FOCUSERS, engine, cls)
        return run_scenario(scenario, time_limit=seconds).trace_sha256

    assert run(FastMapFocuser) == run(MapFocuser)
