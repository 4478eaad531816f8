"""Sweeps: planning, resuming, kill -9 safety, and results that do not depend
on where runs ran (serial, local processes, a Dask LocalCluster)."""

from __future__ import annotations

import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from mapfocus.cli import main
from mapfocus.experiments.bundle import bundle_scenario
from mapfocus.experiments.store import ResultStore, comparable
from mapfocus.experiments.sweep import RunTask, parse_int_list, parse_seeds, plan, run_task, sweep

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "foraging.yaml"
TIME_LIMIT = 4.0
# The sweep of these tests, as the command line writes it.
def args(seeds: str = "2") -> list[str]:
    return ["--team-sizes", "2-3", "--seeds", seeds, "--focus", "on,off",
            "--time-limit", str(TIME_LIMIT)]


ARGS = args()


def small_plan() -> list[RunTask]:
    return plan(bundle_scenario(SCENARIO), team_sizes=[2, 3], seeds=[1, 2],
                focus=["on", "off"], extra={"time_limit": TIME_LIMIT})


def results(path: Path) -> list[dict[str, Any]]:
    with ResultStore(path) as st:
        return [comparable(r) for r in st.rows()]


@pytest.fixture(scope="module")
def serial(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    """The reference: the small sweep run serially in this process."""
    path = tmp_path_factory.mktemp("serial") / "r.sqlite"
    with ResultStore(path) as st:
        report = sweep(small_plan(), st, workers=1, progress=False)
    assert (report.ran, report.skipped, report.failures) == (8, 0, [])
    return results(path)


def test_plan_covers_every_combination_seed_by_seed() -> None:
    tasks = small_plan()
    assert [(t.params.seed, t.params.robots, t.params.focus) for t in tasks] == [
        (1, 2, "on"), (1, 2, "off"), (1, 3, "on"), (1, 3, "off"),
        (2, 2, "on"), (2, 2, "off"), (2, 3, "on"), (2, 3, "off")]
    assert all(t.params.strength == 1.0 for t in tasks)  # the scenario file's
    assert all(t.params.extra == {"time_limit": TIME_LIMIT} for t in tasks)
    assert len({t.key for t in tasks}) == 8
    # Tasks carry contents, not paths.
    assert all(t.bundle.files["rules/foraging.yaml"].startswith("#") for t in tasks)


def test_plan_varies_other_overrides_and_checks_them_up_front() -> None:
    b = bundle_scenario(SCENARIO)
    tasks = plan(b, team_sizes=[2], seeds=[1], strengths=[1.0, 0.5],
                 vary={"compute_rate": [10.0, 100.0]})
    assert [(t.params.strength, t.params.extra) for t in tasks] == [
        (1.0, {"compute_rate": 10.0}), (1.0, {"compute_rate": 100.0}),
        (0.5, {"compute_rate": 10.0}), (0.5, {"compute_rate": 100.0})]
    with pytest.raises(ValueError, match="unknown override 'nope'"):
        plan(b, team_sizes=[2], seeds=[1], extra={"nope": 1})
    with pytest.raises(ValueError, match="strength"):
        plan(b, team_sizes=[2], seeds=[1], strengths=[2.0])
    with pytest.raises(ValueError, match="nothing to run"):
        plan(b, team_sizes=[], seeds=[1])


def test_lists_of_the_command_line() -> None:
    assert parse_seeds("30") == list(range(1, 31))
    assert parse_int_list("2-10") == list(range(2, 11))
    assert parse_int_list("2,4,6") == [2, 4, 6]
    for bad in ("x", "5-3", "1-"):
        with pytest.raises(ValueError):
            parse_int_list(bad)


def test_run_task_is_a_pure_function_of_the_task() -> None:
    task = small_plan()[0]
    a, b = run_task(task), run_task(task)
    assert a["summary"]["trace_sha256"] == b["summary"]["trace_sha256"]
    assert comparable(a["summary"]) == comparable(b["summary"])
    assert a["summary"]["sim_time_s"] == TIME_LIMIT
    assert a["provenance"]["task_wall_s"] >= a["summary"]["wall_s"]


def test_a_rerun_skips_what_is_stored(tmp_path: Path, serial: list[dict[str, Any]]) -> None:
    tasks = small_plan()
    with ResultStore(tmp_path / "r.sqlite") as st:
        first = sweep(tasks[:3], st, workers=1, progress=False)
        again = sweep(tasks, st, workers=1, progress=False)
        assert (first.ran, again.ran, again.skipped, again.total) == (3, 5, 3, 8)
        assert sweep(tasks, st, workers=1, progress=False).ran == 0
    assert results(tmp_path / "r.sqlite") == serial


def test_failures_are_reported_and_not_stored(tmp_path: Path) -> None:
    task = small_plan()[0]
    alien = RunTask(task.bundle, task.params, {**task.code, "sources_sha256": "0" * 64})
    with ResultStore(tmp_path / "r.sqlite") as st:
        report = sweep([alien], st, workers=1, progress=False)
        assert report.ran == 0 and len(st) == 0
        [(params, error)] = report.failures
        assert params == task.params and error.startswith("CodeMismatchError")


@pytest.mark.slow
def test_local_processes_store_what_a_serial_run_does(
        tmp_path: Path, serial: list[dict[str, Any]]) -> None:
    with ResultStore(tmp_path / "r.sqlite") as st:
        report = sweep(list(reversed(small_plan())), st, workers=2, progress=False)
    assert report.failures == [] and report.engine == "2 local processes"
    assert results(tmp_path / "r.sqlite") == serial


@pytest.mark.slow
def test_a_dask_local_cluster_stores_what_a_serial_run_does(
        tmp_path: Path, serial: list[dict[str, Any]]) -> None:
    pytest.importorskip("distributed")
    with ResultStore(tmp_path / "r.sqlite") as st:
        report = sweep(small_plan(), st, workers=2, dask="local", progress=False)
        workers = {r["worker"] for r in st.rows()}
    assert report.failures == []
    assert len(workers) >= 1 and all(w.startswith("tcp://127.0.0.1:") for w in workers)
    assert results(tmp_path / "r.sqlite") == serial


def _count(db: Path) -> int:
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5)
    except sqlite3.Error:
        return 0
    try:
        return int(con.execute("SELECT count(*) FROM runs").fetchone()[0])
    except sqlite3.Error:  # not created yet
        return 0
    finally:
        con.close()


def _children(pid: int) -> list[int]:
    import psutil

    try:
        return [c.pid for c in psutil.Process(pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        return []


@pytest.mark.slow
def test_kill_9_loses_only_runs_in_flight_and_a_rerun_completes(
        tmp_path: Path, serial: list[dict[str, Any]]) -> None:
    import psutil

    db = tmp_path / "r.sqlite"
    # Seeds 1-4: twice the reference sweep, so work is left whenever the kill comes.
    cmd = [sys.executable, "-m", "mapfocus.cli", "experiment", str(SCENARIO),
           *args(seeds="4"), "--db", str(db), "--quiet"]
    rng = random.Random(5)
    for workers in ("1", "2"):  # serial, then a pool whose workers must not outlive it
        before = _count(db)
        proc = subprocess.Popen([*cmd, "--workers", workers], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        try:
            deadline = time.monotonic() + 60
            while _count(db) <= before and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(rng.uniform(0.0, 0.1))  # then at a random point of the next runs
            children = _children(proc.pid)
            proc.send_signal(signal.SIGKILL)
            proc.wait(10)
            _gone, alive = psutil.wait_procs([psutil.Process(c) for c in children
                                              if psutil.pid_exists(c)], timeout=10)
            assert alive == [], "worker processes outlived their killed parent"
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        with ResultStore(db) as st:
            assert st.check() == "ok"
            rows = st.rows()
        assert before < len(rows) < 16
        assert all(r["trace_sha256"] and r["finished_at"] for r in rows)
    out = subprocess.run([*cmd, "--workers", "1"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "already stored" in out.stdout
    rows = results(db)  # every combination exactly once, as if never killed:
    assert sorted((r["seed"], r["robots"], r["focus"]) for r in rows) == sorted(
        (seed, robots, focus) for seed in range(1, 5) for robots in (2, 3)
        for focus in ("on", "off"))
    assert [r for r in rows if r["seed"] <= 2] == serial
    later = plan(bundle_scenario(SCENARIO), team_sizes=[2, 3], seeds=[3, 4],
                 focus=["on", "off"], extra={"time_limit": TIME_LIMIT})
    fresh = {(t.params.seed, t.params.robots, t.params.focus):
             run_task(t)["summary"]["trace_sha256"] for t in later}
    assert {(r["seed"], r["robots"], r["focus"]): r["trace_sha256"] for r in rows
            if r["seed"] > 2} == fresh


def test_cli_experiment_and_export(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                   serial: list[dict[str, Any]]) -> None:
    db = tmp_path / "r.sqlite"
    argv = ["experiment", str(SCENARIO), *ARGS, "--db", str(db), "--workers", "1", "--quiet"]
    assert main(argv) == 0
    assert "8 runs stored, 0 already stored, 0 failed, of 8" in capsys.readouterr().out
    assert main(argv) == 0
    assert "0 runs stored, 8 already stored" in capsys.readouterr().out
    assert results(db) == serial
    assert main(["export", str(db), "-o", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "foraging: 8 runs" in out and "runs.parquet" in out
    assert (tmp_path / "out" / "runs.csv").read_text().count("\n") == 9


@pytest.mark.parametrize(("argv", "code", "message"), [
    (["--team-sizes", "2-x", "--seeds", "1"], 2, "not an integer or a range"),
    (["--team-sizes", "2", "--seeds", "0"], 2, "N >= 1"),
    (["--team-sizes", "2", "--seeds", "1", "--focus", "maybe"], 2, "on and off"),
    (["--team-sizes", "2", "--seeds", "1", "--strength", "3"], 2, "must be in [0, 1]"),
    (["--team-sizes", "2", "--seeds", "1", "--vary", "nope=1,2"], 2, "unknown override"),
    (["--team-sizes", "2", "--seeds", "1", "--workers", "0"], 2, "must be >= 1"),
])
def test_cli_bad_input_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                        argv: list[str], code: int, message: str) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["experiment", str(SCENARIO), "--db", str(tmp_path / "r.sqlite"), *argv])
        raise SystemExit(main(["experiment", str(SCENARIO), *argv]))
    assert exc.value.code == code
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_cli_missing_files_are_clear_errors(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["experiment", str(tmp_path / "none.yaml"), "--team-sizes", "2",
                 "--seeds", "1", "--db", str(tmp_path / "r.sqlite")]) == 1
    assert "cannot read file" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "none.sqlite")]) == 2
    assert "no results store" in capsys.readouterr().err
    (tmp_path / "junk.sqlite").write_text("junk " * 200)
    assert main(["export", str(tmp_path / "junk.sqlite")]) == 1
    assert "cannot open the results store" in capsys.readouterr().err
    assert not os.path.exists(tmp_path / "r.sqlite")
