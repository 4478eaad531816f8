"""A stored row re-runs to its stored trace (issue 16, Acceptance).

For every store under results/ that a sweep of issue 16 made, the quickest of
its rows (fewest robot-seconds) is run again from the scenario file its
sweep ran (docs/experiments.md gives the commands), with the row's
parameters, by the sweep's own :func:`~mapfocus.experiments.sweep.run_task`:
the trace's SHA-256 must be the stored one. The content hash may differ
where a file was reworded since (the rule files' ``$help_call_age``
parameter replaced the literal 3 it binds to): the trace, which is what the
run did, may not.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import pytest

from mapfocus.experiments.bundle import bundle_scenario
from mapfocus.experiments.store import code_identity
from mapfocus.experiments.sweep import RunParams, RunTask, run_task

ROOT = Path(__file__).resolve().parents[1]
#: Each store and the scenario files its sweep ran (by the rows' scenario name).
STORES = {
    "results/reproduction/results.sqlite": {"foraging": "scenarios/foraging.yaml"},
    "results/mechanisms/results.sqlite": {"foraging": "scenarios/foraging.yaml"},
    "results/variants/results.sqlite": {
        "foraging-item-camera": "scenarios/variants/foraging-item-camera.yaml",
        "foraging-item-long": "scenarios/variants/foraging-item-long.yaml"},
}
PRESENT = [s for s in STORES if (ROOT / s).is_file()]


def _quickest(store: Path) -> dict[str, object]:
    with sqlite3.connect(f"file:{store}?mode=ro", uri=True) as db:
        db.row_factory = sqlite3.Row
        row = db.execute("SELECT scenario, robots, seed, focus, strength, extra, trace_sha256 "
                         "FROM runs ORDER BY robots * sim_time_s, params_key LIMIT 1").fetchone()
    return dict(row)


def test_the_reproduction_store_is_there() -> None:
    # the main result of issue 16; the others are checked when present
    assert "results/reproduction/results.sqlite" in PRESENT


@pytest.mark.slow
@pytest.mark.parametrize("store", PRESENT)
def test_the_quickest_stored_row_reruns_to_its_trace(store: str) -> None:
    import json

    row = _quickest(ROOT / store)
    scenario = STORES[store][str(row["scenario"])]
    params = RunParams(int(row["robots"]), int(row["seed"]), str(row["focus"]),
                       None if row["strength"] is None else float(row["strength"]),
                       json.loads(str(row["extra"])))
    task = RunTask(bundle_scenario(ROOT / scenario), params, code_identity())
    assert run_task(task)["summary"]["trace_sha256"] == row["trace_sha256"]
