"""``mapfocus bench sweep``: sweep throughput with one worker and with all cores, and
the overhead per run of the store and the engine, in one run.

The same small sweep (:data:`TEAM`-robot runs of :data:`TIME_LIMIT` simulated
seconds, focus on and off, :data:`SEEDS`) is run twice into fresh stores,
through the very :func:`~mapfocus.experiments.sweep.sweep` users call: with one
worker process, then with one per core. Both stores must hold the same
results, provenance aside. The figures are runs per second and their ratio
(target >= 1.8x on 2 cores).

Overhead per run: what a sweep adds to a run's own simulation loop (the
``wall_s`` of its summary): materialising the bundle and loading it
(``task_wall_s - wall_s`` of each run) plus storing it (timed here: a
``put`` of each stored result into a third, fresh store), as a fraction of the
mean ``wall_s`` of the runs (target < 5% of a 4-robot run).
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from mapfocus.experiments.bundle import bundle_scenario
from mapfocus.experiments.store import PROVENANCE_FIELDS, ResultStore, comparable
from mapfocus.experiments.sweep import plan, sweep

__all__ = ["SCENARIO", "SEEDS", "TEAM", "TIME_LIMIT", "SweepBenchResult", "report", "run"]

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "foraging.yaml"
TEAM, TIME_LIMIT, SEEDS = 4, 200.0, (1, 2, 3, 4, 5, 6)


@dataclass
class SweepBenchResult:
    """The figures of one benchmark run."""

    runs: int
    time_limit: float
    workers: int
    serial_runs_per_s: float
    parallel_runs_per_s: float
    speedup: float
    load_s: float
    store_s: float
    run_wall_s: float
    overhead: float
    identical: bool

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def run(*, scenario: str | Path = SCENARIO, workers: int | None = None,
        seeds: tuple[int, ...] = SEEDS, time_limit: float = TIME_LIMIT) -> SweepBenchResult:
    """Time the sweep with one worker and with ``workers`` (default: one per
    core); measure the overhead per run."""
    n = workers or os.cpu_count() or 1
    tasks = plan(bundle_scenario(scenario), team_sizes=[TEAM], seeds=seeds,
                 focus=["on", "off"], extra={"time_limit": time_limit})
    rates: dict[str, float] = {}
    stored: dict[str, list[dict[str, Any]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, w in (("serial", 1), ("parallel", n)):
            with ResultStore(Path(tmp) / f"{label}.sqlite") as store:
                rates[label] = sweep(tasks, store, workers=w, progress=False).runs_per_s
                stored[label] = store.rows()
        with ResultStore(Path(tmp) / "put.sqlite") as store:
            t0 = time.perf_counter()
            for task, row in zip(tasks, _by_task(tasks, stored["serial"]), strict=True):
                summary = {k: v for k, v in row.items() if k not in PROVENANCE_FIELDS}
                store.put(task.key, summary, {k: row.get(k) for k in PROVENANCE_FIELDS})
            put_s = (time.perf_counter() - t0) / len(tasks)
    rows = stored["serial"]
    load = statistics.mean(r["task_wall_s"] - r["wall_s"] for r in rows)
    wall = statistics.mean(r["wall_s"] for r in rows)
    same = [comparable(r) for r in rows] == [comparable(r) for r in stored["parallel"]]
    return SweepBenchResult(
        runs=len(tasks), time_limit=time_limit, workers=n, serial_runs_per_s=rates["serial"],
        parallel_runs_per_s=rates["parallel"], speedup=rates["parallel"] / rates["serial"],
        load_s=load, store_s=put_s, run_wall_s=wall, overhead=(load + put_s) / wall,
        identical=same)


def _by_task(tasks: list[Any], rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    index = {(r["seed"], r["robots"], r["focus"]): r for r in rows}
    return [index[(t.params.seed, t.params.robots, t.params.focus)] for t in tasks]


def report(r: SweepBenchResult) -> str:
    """The figures, side by side, with their targets."""
    def ok(flag: bool) -> str:
        return "ok" if flag else "MISSED"

    return "\n".join([
        f"sweep of {r.runs} runs ({TEAM} robots, {r.time_limit:g} simulated s, focus on/off)",
        f"  1 worker        {r.serial_runs_per_s:.3f} runs/s",
        f"  {r.workers} workers       {r.parallel_runs_per_s:.3f} runs/s",
        f"  speedup         {r.speedup:.2f}x   (target >= 1.8x on 2 cores) "
        f"{ok(r.speedup >= 1.8)}",
        f"  per run: simulation {r.run_wall_s:.2f} s, bundle + load {r.load_s * 1e3:.1f} ms, "
        f"store {r.store_s * 1e3:.1f} ms",
        f"  overhead        {r.overhead * 100:.2f}% of a run   (target < 5%) "
        f"{ok(r.overhead < 0.05)}",
        f"  check: both stores hold the same results (provenance aside): {r.identical}",
    ])
