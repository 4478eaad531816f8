"""``mapfocus bench sim`` at tiny sizes: every figure is there and finite, the
shares add up, the benchmarked run's trace is a plain run's (wrapping the
instances changes nothing), and the command's ``--quick --json`` parses.
No wall-clock figure is asserted: timing is a benchmark, never a test."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import pytest

from mapfocus.bench import sim
from mapfocus.cli import main
from mapfocus.lang.scenario import load_scenario
from mapfocus.sim.run import run_scenario

DURATION = 1.0


@pytest.fixture(scope="module")
def result() -> sim.SimBenchResult:
    return sim.run(robots=(2, 5), focus=(True, False), durations={2: DURATION, 5: DURATION},
                   floor_steps=5)


def _numbers(data: Any, where: str = "") -> list[tuple[str, float]]:
    """Every number in ``data`` (nested), with where it is."""
    if isinstance(data, bool):
        return []
    if isinstance(data, int | float):
        return [(where, float(data))]
    if isinstance(data, dict):
        return [n for k, v in data.items() for n in _numbers(v, f"{where}.{k}")]
    if isinstance(data, list):
        return [n for k, v in enumerate(data) for n in _numbers(v, f"{where}[{k}]")]
    return []


def test_every_figure_is_there_and_finite(result: sim.SimBenchResult) -> None:
    assert [(c.robots, c.focus) for c in result.cases] == [
        (2, True), (2, False), (5, True), (5, False)]
    data = result.to_json()
    for c, row in zip(result.cases, data["cases"], strict=True):
        assert c.sim_s == DURATION and c.steps == round(DURATION / 0.05)
        assert set(c.shares) == set(sim.CATEGORIES) == set(c.seconds)
        assert sum(c.shares.values()) == pytest.approx(1.0)
        assert all(0.0 <= v <= 1.0 for v in c.shares.values())
        # The categories that every step reaches took time.
        for cat in ("physics", "world", "sensing", "focusing", "scheduling", "deciding",
                    "ticking", "leaves", "team", "tracing"):
            assert c.seconds[cat] > 0, cat
        for name in ("real_time_factor", "robot_s_per_s", "us_per_robot_s",
                     "messages_per_robot_s", "layer_vs_raw", "leaf_us_per_robot_s"):
            assert row[name] is not None and math.isfinite(row[name]) and row[name] >= 0, name
        assert set(row["bounds"]) == {"raw_pymunk", "physics_layer", "world_step", "leaves"}
        for value in (c.raw_pymunk_us, c.physics_layer_us, c.world_step_us, c.batch_io_us,
                      c.peak_rss_mb, c.rss_mb, c.leaf_us_per_tick, c.physics_in_run_us):
            assert math.isfinite(value) and value > 0
        assert c.wrapped_calls > c.robots * c.steps  # several wrapped calls per robot-step
        assert c.robot_s_per_s == pytest.approx(c.robots * c.real_time_factor)
    for where, value in _numbers(data):
        assert math.isfinite(value), where
    json.dumps(data)  # JSON-ready


def test_scaled_cases_keep_the_density(result: sim.SimBenchResult) -> None:
    small, big = result.cases[0], result.cases[2]
    assert (small.arena_side, small.items, small.radio_range) == (10.0, 10, None)
    assert big.arena_side == pytest.approx(10 * math.sqrt(5 / 4))
    assert (big.items, big.radio_range) == (round(10 * 5 / 4), sim.SCALED_RADIO_RANGE)
    sc = sim.scaled(load_scenario(sim.SCENARIO), 1000)
    assert (sc.arena.width, sc.arena.height, sc.items.count) == (
        pytest.approx(10 * math.sqrt(250)), pytest.approx(10 * math.sqrt(250)), 2500)
    assert (sc.arena.home_size, sc.arena.home_corner, sc.team.size) == (2.0, "sw", 1000)


def test_benchmarked_run_gives_the_plain_runs_trace(result: sim.SimBenchResult) -> None:
    for c in result.cases:
        sc = sim.scaled(load_scenario(sim.SCENARIO), c.robots).with_overrides(focus=c.focus)
        assert c.trace_sha256 == run_scenario(sc, time_limit=DURATION).trace_sha256


def test_report_shows_every_figure(result: sim.SimBenchResult) -> None:
    text = sim.report(result)
    for label in ("real-time factor", "robot-seconds per second", "wall us per robot-second",
                  *sim.CATEGORIES, "messages delivered per robot-second", "peak RSS",
                  "raw pymunk Space.step", "physics layer Physics.step",
                  "SimWorld.step, no minds", "leaf work x tick rate",
                  "physics layer / raw pymunk", "wrapped calls per robot-step",
                  "its pymunk.batch read + write alone"):
        assert label in text, label
    assert "2 on" in text and "5 off" in text


def test_cli_quick_json_parses(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "sim", "--quick", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [(c["robots"], c["focus"]) for c in data["cases"]] == [
        (4, True), (4, False), (10, True), (10, False)]
    assert all(c["sim_s"] == 3.0 and c["real_time_factor"] > 0 for c in data["cases"])


def test_cli_refuses_bad_team_sizes(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["bench", "sim", "--robots", "4,x"])
    assert exit_.value.code == 2
    assert "expected team sizes like 4,10" in capsys.readouterr().err


@pytest.mark.parametrize("robots", [100, 1000])
def test_the_shipped_scaled_scenarios_are_the_bench_cases(robots: int) -> None:
    # `mapfocus run scenarios/foraging-N.yaml` and `bench sim`'s N-robot case
    # must be one scenario, or their speeds could not be compared.
    import dataclasses

    shipped = load_scenario(f"scenarios/foraging-{robots}.yaml")
    bench = sim.scaled(load_scenario(sim.SCENARIO), robots)
    differ = [f.name for f in dataclasses.fields(bench)
              if f.compare and getattr(bench, f.name) != getattr(shipped, f.name)]
    assert differ == ["path"]


def test_the_bench_s_scaled_case_has_the_shipped_file_s_trace() -> None:
    # The name is in the trace header: the bench's digest is `mapfocus run`'s.
    shipped = load_scenario("scenarios/foraging-100.yaml")
    case = sim.run(robots=(100,), focus=(True,), durations={100: 0.2}, floor_steps=1,
                   reference=False).cases[0]
    assert case.trace_sha256 == run_scenario(shipped, time_limit=0.2).trace_sha256


def test_the_budget_sets_the_fixed_part_against_the_target(result: sim.SimBenchResult) -> None:
    """No target at 2 or 5 robots: the budget figures are "none", not made up;
    the fixed part (trees, Selector, raw pymunk) is what the run measured, and
    the ceiling is the factor that part alone allows."""
    c = result.cases[0]
    assert math.isnan(c.target) and math.isnan(c.budget) and math.isnan(c.rest_needed_cut)
    mind = sum(c.seconds[k] for k in ("ticking", "leaves", "deciding"))
    fixed = mind / (c.robots * c.sim_s) * 1e6 + c.raw_pymunk_us * c.steps_per_s / c.robots
    assert c.fixed_us_per_robot_s == pytest.approx(fixed)
    assert c.ceiling == pytest.approx(1e6 / (fixed * c.robots))
    assert c.ceiling > c.real_time_factor  # the rest costs something
    row = result.to_json()["cases"][0]
    assert row["target"] is None and row["budget"] is None and row["ceiling"] > 0
    # With a target, the cut of the rest follows from the budget.
    at_ten = sim.CaseResult(**{**{f.name: getattr(c, f.name)
                                  for f in dataclasses.fields(c)}, "robots": 10})
    assert at_ten.budget == pytest.approx(1e6 / (150 * 10))
    left = at_ten.budget - at_ten.fixed_us_per_robot_s
    rest = at_ten.us_per_robot_s - at_ten.fixed_us_per_robot_s
    assert at_ten.rest_needed_cut == (pytest.approx(rest / left) if left > 0 else math.inf)
    text = sim.report(result)
    for label in ("budget, us per robot-second", "trees + Selector", "factor if all else were free",
                  "all else must get cheaper by"):
        assert label in text, label
