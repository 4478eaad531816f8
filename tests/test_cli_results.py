"""``mapfocus plot`` and ``mapfocus report`` over a real (tiny) sweep."""

from __future__ import annotations

from pathlib import Path

import pytest

from mapfocus.cli import main

SCENARIO = str(Path(__file__).resolve().parents[1] / "scenarios" / "foraging.yaml")


@pytest.fixture(scope="module")
def db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("sweep") / "results.sqlite"
    code = main(["experiment", SCENARIO, "--team-sizes", "2,3,4", "--seeds", "1",
                 "--focus", "on,off", "--time-limit", "8", "--workers", "1", "--quiet",
                 "--db", str(path)])
    assert code == 0
    return path


def test_plot_writes_the_figures(db: Path, tmp_path: Path) -> None:
    assert main(["plot", str(db), "-o", str(tmp_path)]) == 0
    for name in ("fig6", "fig7", "switches"):
        assert (tmp_path / f"{name}.png").stat().st_size > 0
        assert (tmp_path / f"{name}.svg").stat().st_size > 0


def test_report_evaluates_every_claim(db: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", str(db)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# Map Focus experiments")
    assert out.count("**Claim ") == 4
    assert "REPRODUCED" in out


def test_report_reads_several_stores_with_a_verdict_per_regime(
        db: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 16: one store per sweep; ``report A B`` gives the verdict table over
    every regime (here a second store of another compute rate), and a hash
    prefix that none of them has is an error, exit 1."""
    other = tmp_path / "rate.sqlite"
    assert main(["experiment", SCENARIO, "--team-sizes", "2,3,4", "--seeds", "1",
                 "--focus", "on,off", "--time-limit", "8", "--workers", "1", "--quiet",
                 "--vary", "compute_rate=1", "--db", str(other)]) == 0
    capsys.readouterr()
    assert main(["report", str(db), str(other)]) == 0
    out = capsys.readouterr().out
    assert "## Verdicts by regime" in out
    table = out.split("## Verdicts by regime")[1].split("\n\n")[1].splitlines()
    assert [ln.split("|")[2].strip() for ln in table[2:]] == [
        "compute rate free, strength 1", "compute rate 1 units/s, strength 1"]
    assert main(["report", str(db), str(other), "--code-hash", "zzzz"]) == 1
    assert "no run of these stores has the hashes given" in capsys.readouterr().err
    assert main(["report", str(db), str(tmp_path / "none.sqlite")]) == 2


def test_missing_store_is_a_usage_error(tmp_path: Path,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", str(tmp_path / "none.sqlite")]) == 2
    assert "no results store" in capsys.readouterr().err


@pytest.mark.parametrize(("command", "out"), [("experiment", "--db"), ("reproduce", "-o")])
def test_a_worker_count_below_one_is_a_usage_error(
        command: str, out: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([command, "scenarios/foraging.yaml", "--workers", "0", out, str(tmp_path / "x")])
    assert exit_.value.code == 2
    assert "--workers: must be >= 1: 0" in capsys.readouterr().err
