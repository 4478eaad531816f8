"""The issue-5 main job (``mapfocus reproduce``) and the sweep benchmark, on tiny sweeps."""

from __future__ import annotations

from pathlib import Path

import pytest

from mapfocus.bench import sweep as bench_sweep
from mapfocus.cli import main
from mapfocus.experiments.reproduce import FULL, QUICK, reproduce
from mapfocus.experiments.store import ResultStore

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "foraging.yaml"


@pytest.mark.slow  # a sweep of six runs, twice
def test_reproduce_runs_plots_reports_and_resumes(tmp_path: Path) -> None:
    first = reproduce(SCENARIO, tmp_path, quick=True, team_sizes=[2, 3, 4], seeds=[1],
                      time_limit=6.0, workers=1, progress=False)
    assert first.sweep is not None and first.sweep.ran == 6
    assert first.report.read_text().startswith("# Map Focus experiments")
    assert {p.name for p in first.figures} >= {"fig6.png", "fig6.svg", "fig7.png", "fig7.svg"}
    with ResultStore(first.db) as store:
        assert {r["time_limit_s"] for r in store.rows()} == {6.0}  # the override, not 600 s
    again = reproduce(SCENARIO, tmp_path, quick=True, team_sizes=[2, 3, 4], seeds=[1],
                      time_limit=6.0, workers=1, progress=False)
    assert again.sweep is not None and (again.sweep.ran, again.sweep.skipped) == (0, 6)
    with ResultStore(first.db) as store:
        assert len(store) == 6


def test_cli_reproduce_prints_where_everything_went(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reproduce", str(SCENARIO), "-o", str(tmp_path), "--quick", "--workers", "1",
                 "--team-sizes", "2,3", "--seeds", "1", "--time-limit", "4", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert f"report:  {tmp_path / 'report.md'}" in out and "figure:  " in out
    # Team sizes 2 and 3, seed 1, focus on and off: the options', not the preset's 24 runs.
    assert "4 runs stored" in out
    with ResultStore(tmp_path / "results.sqlite") as store:
        assert {(r["robots"], r["seed"], r["time_limit_s"]) for r in store.rows()} == {
            (2, 1, 4.0), (3, 1, 4.0)}


def test_the_presets_stay_as_documented() -> None:
    # The command's help and the README promise these sweeps.
    assert (QUICK.team_sizes, QUICK.seeds, QUICK.time_limit) == ((2, 3, 4, 5), (1, 2, 3), 600.0)
    assert (FULL.team_sizes, FULL.seeds, FULL.time_limit) == (
        tuple(range(2, 11)), tuple(range(1, 31)), None)


@pytest.mark.parametrize("value", ["0", "-3", "nan", "soon"])
def test_cli_reproduce_refuses_a_time_limit_that_is_not_positive(
        value: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["reproduce", str(SCENARIO), "-o", str(tmp_path), "--time-limit", value])
    assert exit_.value.code == 2
    assert "--time-limit" in capsys.readouterr().err
    assert not (tmp_path / "results.sqlite").exists()


@pytest.mark.slow
def test_sweep_bench_compares_serial_and_parallel_stores() -> None:
    r = bench_sweep.run(workers=2, seeds=(1,), time_limit=3.0)
    assert r.runs == 2 and r.identical
    assert r.serial_runs_per_s > 0 and r.parallel_runs_per_s > 0 and r.overhead > 0
    assert "speedup" in bench_sweep.report(r)


@pytest.mark.slow
def test_a_crashed_reproduction_resumes_to_the_same_store(tmp_path: Path) -> None:
    """kill -9 in the middle of the sweep, then run again: every combination
    once, identical to an uninterrupted sweep, and the figures and report made."""
    import signal
    import sqlite3
    import subprocess
    import sys
    import time

    from mapfocus.experiments.store import comparable

    crashed = tmp_path / "crashed"
    proc = subprocess.Popen([sys.executable, "-m", "mapfocus.cli", "reproduce", str(SCENARIO),
                             "-o", str(crashed), "--quick", "--team-sizes", "2-4",
                             "--seeds", "2", "--time-limit", "6", "--workers", "1", "--quiet"],
                            stdout=subprocess.DEVNULL)
    db = crashed / "results.sqlite"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as c:
                if c.execute("select count(*) from runs").fetchone()[0] >= 2:
                    break
        except sqlite3.Error:
            pass
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    with ResultStore(db) as store:
        assert 2 <= len(store) < 12
    # The same sweep as the command's options, through the function's parameters.
    resumed = reproduce(SCENARIO, crashed, quick=True, team_sizes=(2, 3, 4), seeds=(1, 2),
                        time_limit=6.0, workers=1, progress=False)
    clean = reproduce(SCENARIO, tmp_path / "clean", quick=True, team_sizes=(2, 3, 4),
                      seeds=(1, 2), time_limit=6.0, workers=1, progress=False)
    assert resumed.sweep is not None and resumed.sweep.skipped >= 2
    with ResultStore(resumed.db) as a, ResultStore(clean.db) as b:
        assert [comparable(r) for r in a.rows()] == [comparable(r) for r in b.rows()]
        assert len(a) == 12
    assert resumed.report.is_file() and resumed.figures
