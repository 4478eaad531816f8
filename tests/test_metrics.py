"""Each metric's vectorised mask agrees exactly with its scalar IsLocal, at
every focus strength, including on the boundary; bounds are sound."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapfocus.errors import RegistryError
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.metrics import (
    NO_CONTEXT,
    AddressedToMe,
    All,
    AnyOf,
    Batch,
    BehaviourIn,
    ConcernsPartner,
    ConcernsWithin,
    EverywhereMetric,
    FieldOfView,
    HeldItem,
    Metric,
    MetricRegistry,
    Not,
    Param,
    Radius,
    Ttl,
)
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point, distance2d
from mapfocus.model.worldobject import WorldObject

METRICS: list[Metric] = [
    Radius(1.5), Radius(2.0, dims=2), FieldOfView(90.0, 3.0), FieldOfView(360.0, 1.0),
    EverywhereMetric(), Ttl(3.0), AddressedToMe(), AddressedToMe(broadcast=False),
    ConcernsWithin(2.0), ConcernsPartner(), HeldItem(), BehaviourIn(["wander"]),
    All([Radius(2.0), Ttl(3.0)]), AnyOf([Radius(1.0), AddressedToMe()]), Not(Radius(1.0)),
]
grid_coord = st.sampled_from([-3.0, -2.0, -1.5, -1.0, 0.0, 1.0, 1.5, 2.0, 3.0])
any_coord = st.one_of(grid_coord, st.floats(-5, 5, allow_nan=False))
point = st.builds(Point, any_coord, any_coord, st.sampled_from([0.0, 0.0, 0.5]))
who = st.sampled_from([None, "*", "r1", "r2", "i0", "i1"])


@st.composite
def objects(draw: Any) -> list[WorldObject]:
    n = draw(st.integers(0, 12))
    return [
        WorldObject(
            f"i{k}", "thing", draw(st.one_of(point, st.just(EVERYWHERE))),
            {"addressee": draw(who), "concerns": draw(who), "sender": draw(who)},
            timestamp=10.0 - draw(st.sampled_from([0.0, 2.0, 3.0, 3.75, 4.29, 6.0])),
        )
        for k in range(n)
    ]


class _Ctx:
    def __init__(self, objs: list[WorldObject]) -> None:
        self.by_id = {o.id: o for o in objs}

    def lookup(self, object_id: str) -> WorldObject | None:
        return self.by_id.get(object_id)


@settings(max_examples=300)
@given(
    objs=objects(),
    pose=point,
    heading=st.one_of(st.sampled_from([0.0, math.pi / 2, math.pi, -math.pi]),
                      st.floats(-math.pi, math.pi)),
    metric=st.sampled_from(METRICS),
    strength=st.sampled_from([1.0, 0.8, 0.5, 0.1]),
    partner=who,
    behaviour=st.sampled_from([None, "wander"]),
    held=st.sampled_from([None, "i0", "i3"]),
)
def test_mask_equals_scalar_local(objs: list[WorldObject], pose: Point, heading: float,
                                  metric: Metric, strength: float, partner: str | None,
                                  behaviour: str | None, held: str | None) -> None:
    m = metric.scaled(strength)
    state = RobotState("r1", pose, heading, 10.0, held, partner, behaviour)
    ctx = _Ctx(objs)
    vec = m.mask(Batch.of(objs), state, ctx)
    scalar = [m.local(o, state, ctx) for o in objs]
    assert vec.dtype == np.bool_
    assert vec.tolist() == scalar
    bound = m.bound()
    if bound is not None:  # nothing beyond the bound is ever local
        for o, is_local in zip(objs, scalar, strict=True):
            if is_local:
                assert distance2d(o.location, pose) <= bound


@pytest.mark.parametrize("metric", METRICS, ids=lambda m: m.name)
def test_strength_relaxes_monotonically(metric: Metric) -> None:
    objs = [WorldObject(f"i{k}", "thing", Point(x, y), timestamp=10.0 - age)
            for k, (x, y, age) in enumerate((x, y, a) for x in range(-4, 5) for y in range(-4, 5)
                                            for a in (0.0, 3.5))]
    state = RobotState("r1", Point(0, 0), 0.3, 10.0)
    sets = []
    for s in (1.0, 0.75, 0.5, 0.25):
        m = metric.scaled(s)
        sets.append({o.id for o in objs if m.local(o, state, NO_CONTEXT)})
    if metric.name != "not":
        assert all(a <= b for a, b in itertools.pairwise(sets))
    else:
        assert all(a >= b for a, b in itertools.pairwise(sets))


def test_strength_zero_is_focus_off_and_one_is_declared() -> None:
    cfg = FocusConfig({"item": Radius(1.0), "communication": AddressedToMe(broadcast=False)})
    far = WorldObject("i", "item", Point(50, 0))
    msg = WorldObject("m", "communication", EVERYWHERE, {"addressee": "r9"})
    me = RobotState("r1")
    assert cfg.with_strength(0.0).off
    assert cfg.with_strength(0.0).is_local(far, me) and cfg.with_strength(0.0).is_local(msg, me)
    assert not cfg.is_local(far, me) and not cfg.is_local(msg, me)
    # in between: geometric metrics relax, addressed-to-me is untouched
    assert cfg.with_strength(0.01).is_local(far, me)
    assert not cfg.with_strength(0.01).is_local(msg, me)
    assert cfg.with_strength(0.5).metric_for("item").bound() == pytest.approx(2.0)


def test_fov_scaling_rule() -> None:
    fov = FieldOfView(90.0, 2.0).scaled(0.5)
    assert isinstance(fov, FieldOfView)
    assert fov.range == pytest.approx(4.0)
    assert fov.half_angle == pytest.approx(math.pi - 0.5 * (math.pi - math.pi / 4))


def test_registry_rejects_duplicates_and_unknown_names() -> None:
    reg = MetricRegistry.with_builtins()
    with pytest.raises(RegistryError):
        reg.register(Radius)
    with pytest.raises(RegistryError, match="unknown metric"):
        reg.build("radios", {})
    with pytest.raises(RegistryError, match="needs distance"):
        reg.build("radius", {})


def test_user_metric_with_bound_from_parameter() -> None:
    reg = MetricRegistry.with_builtins()

    @reg.function("square", params={"half": Param("float", min=0)}, bound="half")
    def square(obj: WorldObject, state: RobotState, ctx: Any, *, half: float) -> bool:
        loc = obj.location
        return isinstance(loc, Point) and max(abs(loc.x - state.pose.x),
                                              abs(loc.y - state.pose.y)) <= half

    m = reg.build("square", {"half": 1.0})
    assert m.bound() == 1.0
    assert m.local(WorldObject("a", "item", Point(0.9, -0.9)), RobotState("r1"), NO_CONTEXT)
    assert "square" in reg.names()


def test_plugin_metrics_come_from_entry_points(monkeypatch: pytest.MonkeyPatch) -> None:
    """A package declares `[project.entry-points."mapfocus.metrics"]`; the entry
    is a callable that receives the registry and registers its metrics."""
    import mapfocus.registry as registry_module
    from mapfocus.lang.plugins import Plugins
    from mapfocus.lang.rules import load_rules_text

    def register(registry: MetricRegistry) -> None:
        @registry.function("north_of_me")
        def north_of_me(obj: WorldObject, state: RobotState, ctx: Any) -> bool:
            loc = obj.location
            return isinstance(loc, Point) and loc.y > state.pose.y

    class FakeEntryPoint:
        name, value, group = "demo-plugin", "demo:register", "mapfocus.metrics"

        def load(self) -> Any:
            return register

    groups: list[str] = []

    def fake_entry_points(*, group: str) -> list[FakeEntryPoint]:
        groups.append(group)
        return [FakeEntryPoint()] if group == FakeEntryPoint.group else []

    monkeypatch.setattr(registry_module, "entry_points", fake_entry_points)
    reg = MetricRegistry.with_builtins().defer_plugins()  # as the default bundle's is
    assert groups == []  # nothing is loaded before the registry is read
    rules = load_rules_text("version: 1\nkind: rules\nfocus: {metrics: {item: north_of_me}}\n",
                            plugins=Plugins(metrics=reg))
    assert groups[0] == "mapfocus.metrics"
    cfg = rules.focus
    me = RobotState("r1", Point(0, 0))
    assert cfg.is_local(WorldObject("a", "item", Point(0, 1)), me)
    assert not cfg.is_local(WorldObject("b", "item", Point(0, -1)), me)
