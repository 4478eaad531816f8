"""The small-map workload of ``mapfocus bench focus``: its figures exist, and the
batched prototype keeps exactly what the per-robot Map Focuser keeps.

No timing is asserted (a benchmark, never a test): only that every figure is
there and finite, at tiny sizes.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mapfocus.bench import smallmaps
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.metrics import (
    All,
    AnyOf,
    ConcernsWithin,
    EverywhereMetric,
    HeldItem,
    Metric,
    Not,
    Radius,
    Ttl,
)
from mapfocus.lang.rules import load_rules
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldobject import WorldObject


def test_figures_exist_and_are_finite_at_tiny_sizes() -> None:
    cases = smallmaps.run(sizes=(6, 15), robots=4, passes=2, seed=3)
    assert [c.n_objects for c in cases] == [6, 15]
    for c in cases:
        row = dataclasses.asdict(c)
        for key in ("refocus_us", "full_pass_us", "python_us", "batched_us", "writer_us",
                    "refocus_vs_python", "full_vs_python", "refocus_vs_batched",
                    "full_vs_batched"):
            assert math.isfinite(row[key]) and row[key] > 0, key
        # the first pass and two more, for every robot
        assert c.masks_checked == 4 * 3 and c.robots == 4
    text = smallmaps.report(cases)
    assert "(c) covers" in text and "addressed_to_me" in text


def _random_metric(rng: np.random.Generator) -> Metric:
    r = float(rng.uniform(0.5, 4.0))
    dims = int(rng.choice([2, 3]))
    t = float(rng.uniform(1.0, 40.0))
    pick = int(rng.integers(6))
    conj: Metric = All([Radius(r, dims=dims), Ttl(t)])
    return [Radius(r, dims=dims), Ttl(t), conj, AnyOf([HeldItem(), conj]),
            AnyOf([conj, HeldItem()]), EverywhereMetric()][pick]


def _ids_by_robot(w: smallmaps.Workload) -> list[set[str]]:
    mask, _ = w.batched.masks()
    return w.batched.local_ids(mask)


@pytest.mark.parametrize("seed", range(6))
def test_batched_masks_equal_the_per_robot_focusers_on_random_data(seed: int) -> None:
    rng = np.random.default_rng(seed)
    shipped = load_rules(smallmaps.FOCUS_RULES).focus
    configs = [
        shipped,
        shipped.with_strength(float(rng.uniform(0.2, 0.9))),  # scaled radii and TTLs
        shipped.switched_off(),  # IsLocal always true
        FocusConfig({t: _random_metric(rng) for t in ("item", "robot", "home", "communication")},
                    default=_random_metric(rng)),
    ]
    for cfg in configs:
        n = int(rng.integers(3, 60))
        w = smallmaps.build(n, robots=5, seed=seed, focus=cfg)
        for _ in range(8):
            w.advance()
            w.refocus_all()
            batched = _ids_by_robot(w)
            for k, focuser in enumerate(w.incremental):
                assert batched[k] == focuser.focused_map.ids(), (cfg, k)


def test_the_workload_check_catches_a_wrong_mask() -> None:
    # The benchmark's own assertion is not vacuous: a batched mask that drops
    # one object the focuser keeps is reported.
    w = smallmaps.build(30, robots=3, seed=1)
    mask, _ = w.batched.masks()
    kept = np.flatnonzero(mask)
    assert len(kept)
    mask[kept[0]] = False
    with pytest.raises(AssertionError, match="focused maps differ"):
        w.check(mask)


def test_shipped_metrics_the_prototype_covers_and_leaves_out() -> None:
    shipped = load_rules(smallmaps.FOCUS_RULES).focus
    for t in ("item", "robot", "home", "obstacle", "communication"):
        smallmaps.soa_form(shipped.metric_for(t))
    for metric in (shipped.metric_for("intention"), ConcernsWithin(2.0), Not(Ttl(3)),
                   AnyOf([Radius(1.0), Ttl(2.0)])):
        with pytest.raises(smallmaps.UnsupportedMetricError):
            smallmaps.soa_form(metric)


@pytest.mark.parametrize("dims", [2, 3])
def test_batched_masks_equal_the_scalar_metric_in_three_dimensions(dims: int) -> None:
    # The workload is planar (z = 0); here points and robots leave the plane.
    rng = np.random.default_rng(dims)
    cfg = FocusConfig({"item": All([Radius(1.0, dims=dims), Ttl(5.0)])})
    robots = 4
    b = smallmaps.Batched(cfg, robots, robots * 41)
    objs: list[list[WorldObject]] = []
    for k in range(robots):
        mine = [WorldObject(f"i{j}", "item", Point(*rng.uniform(-1.2, 1.2, size=3).tolist()),
                            timestamp=float(rng.uniform(0.0, 10.0))) for j in range(40)]
        mine.append(WorldObject("nowhere", "item", EVERYWHERE, timestamp=10.0))
        for o in mine:
            b.add(k, o)
        objs.append(mine)
    states = [RobotState(f"r{k}", Point(*rng.uniform(-0.3, 0.3, size=3).tolist()), time=10.0)
              for k in range(robots)]
    for k, s in enumerate(states):
        b.set_state(k, s)
    got = b.local_ids(b.masks()[0])
    for k, s in enumerate(states):
        want = {o.id for o in objs[k] if cfg.is_local(o, s)}
        assert got[k] == want and "nowhere" not in want
