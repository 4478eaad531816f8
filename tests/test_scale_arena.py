"""``scale_arena``: sweeps over team sizes at the shipped density (issue 16, sweep C).

The compute, load and dynamic-item sweeps run teams of up to 20 robots in an
arena scaled as ``mapfocus bench sim`` scales it; the override must be that
scaling exactly, and nothing at or below the scenario's own team size.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from mapfocus.bench.sim import scaled
from mapfocus.experiments.bundle import bundle_scenario
from mapfocus.experiments.overrides import RawValue
from mapfocus.experiments.sweep import plan
from mapfocus.lang.scenario import SCALED_RADIO_RANGE, load_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "foraging.yaml"


@pytest.mark.parametrize("robots", [6, 8, 10, 20, 100])
def test_scale_arena_is_the_bench_scaling(robots: int) -> None:
    base = load_scenario(SCENARIO)
    sc = base.with_overrides(robots=robots, scale_arena=True)
    bench = scaled(base, robots)
    assert dataclasses.replace(bench, name=base.name) == sc
    k = (robots / 4) ** 0.5
    assert sc.arena.width == pytest.approx(10 * k) and sc.arena.home_size == 2.0
    assert sc.items.count == round(10 * robots / 4)
    assert sc.radio.range == SCALED_RADIO_RANGE


@pytest.mark.parametrize("robots", [2, 3, 4])
def test_scale_arena_changes_nothing_up_to_the_scenarios_team(robots: int) -> None:
    base = load_scenario(SCENARIO)
    assert base.with_overrides(robots=robots, scale_arena=True) == base.with_overrides(
        robots=robots)


def test_a_sweep_sets_it_from_the_command_line_typed() -> None:
    bundle = bundle_scenario(SCENARIO)
    tasks = plan(bundle, team_sizes=[2, 20], seeds=[1], focus=["on"],
                 extra={"scale_arena": RawValue("on")})
    assert [t.params.extra for t in tasks] == [{"scale_arena": True}] * 2
    with pytest.raises(ValueError, match="scale_arena"):
        plan(bundle, team_sizes=[2], seeds=[1], focus=["on"],
             extra={"scale_arena": RawValue("lots")})
