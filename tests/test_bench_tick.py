"""``mapfocus bench tick`` runs both sections end to end at tiny sizes: the
synthetic engine tree and the compiled foraging trees, lean against stock,
with identical status traces (no timing asserted)."""

from __future__ import annotations

import json
from typing import Any

import pytest

from mapfocus.bench import tick
from mapfocus.robot.compiler import DecisionIs


@pytest.fixture(scope="module")
def result() -> tick.TickBenchResult:
    return tick.run(robots=(1, 3), repeats=1, seed=3, ticks_per_size=60, forage_ticks=30,
                    forage_max_steps=12)


def test_report_shows_both_sections_with_their_verdicts(result: tick.TickBenchResult) -> None:
    text = tick.report(result)
    engine, _, forage = text.partition("[2] compiled foraging trees")
    assert engine.startswith("[1] engine: synthetic tree") and forage
    assert "31-node behaviour selector" in engine
    assert "rules/foraging.yaml" in forage and f"{result.forage_nodes} nodes" in forage
    for section in (engine, forage):
        assert "target >= 10x" in section
        assert section.count(" ok") + section.count("MISSED") >= 2  # a verdict per size
        assert "status" in section and "identical" in section and "DIFFER" not in section
    assert "leaf work" in forage and "dilutes the ratio" in forage
    assert "zero-cost-engine bound (stock / leaf)" in forage and "engine only" in forage
    assert "twin's worlds DIFFER" not in forage
    assert "brain.tree.tick()" in forage


def test_foraging_traces_identical_and_figures_positive(result: tick.TickBenchResult) -> None:
    assert result.forage_nodes >= 30
    assert result.forage_traces_identical and result.forage_worlds_identical
    assert [s.robots for s in result.forage_sizes] == [1, 3]
    # ~30 robot-ticks, capped at 12 ticks per robot, at least 10 (FORAGE_MIN_STEPS)
    assert [s.ticks_per_robot for s in result.forage_sizes] == [12, 10]
    for s in result.forage_sizes:
        assert s.traces_identical and s.worlds_identical and s.first_difference is None
        assert s.worlds == 1
        assert s.ticks_timed == s.ticks_per_robot * s.robots
        for value in (s.lean_us, s.stock_us, s.ratio, s.lean_median_us, s.stock_median_us,
                      s.lean_first_us, s.stock_first_us):
            assert value > 0
        assert sum(s.decisions.values()) == (s.ticks_per_robot + 1) * s.robots
        # The twin ran as the timed lean build did, and its leaves were timed:
        # every tick calls at least the two decision guards it reaches.
        assert s.probe_identical and s.leaf_us > 0 and s.leaf_calls >= 2
        assert s.ceiling == s.stock_us / s.leaf_us
        assert s.engine_ratio == (s.stock_us - s.leaf_us) / (s.lean_us - s.leaf_us)
    assert result.traces_identical and result.states_identical
    for e in result.sizes:
        assert e.lean_us > 0 and e.stock_us > 0 and e.ratio > 0


def test_figures_are_json(result: tick.TickBenchResult) -> None:
    figures: dict[str, Any] = json.loads(json.dumps(result.to_json()))
    assert figures["forage_nodes"] == result.forage_nodes
    assert figures["forage_traces_identical"] is True
    assert {"lean_us", "stock_us", "ratio", "traces_identical", "leaf_us", "ceiling",
            "engine_ratio", "probe_identical"} <= set(figures["forage_sizes"][0])
    assert len(figures["sizes"]) == len(figures["forage_sizes"]) == 2


def test_robots_are_split_into_worlds_of_bounded_size() -> None:
    n = 2 * tick.ROBOTS_PER_WORLD + 7
    worlds = tick._forage_worlds(n, seed=5)
    sizes = [len(world.robots) for world, _ in worlds]
    assert len(sizes) == 3 and sum(sizes) == n and max(sizes) - min(sizes) <= 1
    ids = [r.robot_id for world, _ in worlds for r in world.robots]
    assert len(set(ids)) == n  # one blackboard namespace per robot
    again = tick._forage_worlds(n, seed=5)
    assert [w.trace_sha256() for w, _ in worlds] == [w.trace_sha256() for w, _ in again]
    assert [s for _, s in worlds] == [s for _, s in again]
    assert [w.items() for w, _ in worlds] == [w.items() for w, _ in again]


def test_a_stock_tree_that_ticks_differently_is_caught(monkeypatch: pytest.MonkeyPatch) -> None:
    build = tick._forage_build

    def broken(*args: Any, lean: bool, **kwargs: Any) -> Any:
        b = build(*args, lean=lean, **kwargs)
        if not lean:  # every stock decision guard fails: those branches never run
            for nodes in b.nodes:
                for node in nodes:
                    if isinstance(node, DecisionIs):
                        node.update = lambda: tick.F  # type: ignore[method-assign]
        return b

    monkeypatch.setattr(tick, "_forage_build", broken)
    r = tick.run(robots=(2,), repeats=1, seed=3, ticks_per_size=20, forage_max_steps=3)
    assert not r.forage_traces_identical
    assert r.forage_sizes[0].first_difference is not None
    assert "DIFFER" in tick.report(r)


def test_a_twin_that_runs_differently_is_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    """The leaf figures come from a twin run: if it does not replay the timed
    run, the report says its figures are unreliable."""
    probe = tick._probe_leaves

    def diverging(*args: Any, traces: list[str], **kwargs: Any) -> Any:
        return probe(*args, traces=["not the timed run's"] * len(traces), **kwargs)

    monkeypatch.setattr(tick, "_probe_leaves", diverging)
    r = tick.run(robots=(2,), repeats=1, seed=3, ticks_per_size=20, forage_max_steps=3)
    assert not r.forage_sizes[0].probe_identical
    assert "twin's worlds DIFFER" in tick.report(r)
