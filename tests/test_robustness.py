"""The robustness table (issue 13 point 2): every column on hand-computed stores."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from mapfocus.cli import main
from mapfocus.experiments.robustness import (
    Bound,
    RobustnessError,
    RobustnessRow,
    robustness_rows,
    robustness_table,
)
from mapfocus.experiments.store import ResultStore, RunKey, params_key, provenance

LIMIT = 100.0


def put(st: ResultStore, scenario: str, robots: int, seed: int, done: float | None, *,
        violations: int = 0, idle: float | None = 0.0, code: str = "k1",
        strength: float = 1.0, extra: dict[str, Any] | None = None,
        release: list[dict[str, Any]] | None = None) -> None:
    """Store one synthetic run through the store's own API (as experiment does)."""
    params = {"robots": robots, "seed": seed, "focus": "on", "strength": strength,
              "extra": extra or {}}
    summary: dict[str, Any] = {
        "scenario": scenario, "robots": robots, "seed": seed, "focus": "on",
        "strength": strength, "ablation": "", "focus_exempt": [], "compute_rate": None,
        "completion_s": done, "timed_out": done is None, "time_limit_s": LIMIT,
        "violations": violations, "delivered": 10 if done is not None else 3, "pucks": 10}
    if idle is not None:
        summary["idle_at_end_s"] = idle
    if release is not None:
        summary["partner_release"] = release
    key = RunKey("c-" + scenario, code, params_key(params))
    assert st.put(key, summary, provenance(started=1e9, finished=1e9 + 1, task_wall_s=1.0))


def fill(st: ResultStore) -> None:
    """The hand-computed store of :func:`test_every_column` (comments: the expected values)."""
    # Baseline, 4 robots: 40, 50, 60, censored -> KM 0.75, 0.5 (flat to 60): median 55.
    for seed, done in ((1, 40.0), (2, 50.0), (3, 60.0), (4, None)):
        put(st, "foraging", 4, seed, done)
    put(st, "foraging", 8, 1, 30.0)
    # faults-a, 4 robots. Pairs: 70-40=30, 100(cens.)-50=50, 100(cens.)-60=40 -> median
    # 40, a lower bound; seed 5 has no baseline run. Seed 2 is idle 80 s > 60: a stall.
    put(st, "faults-a", 4, 1, 70.0, violations=2)
    put(st, "faults-a", 4, 2, None, idle=80.0)
    put(st, "faults-a", 4, 3, None, idle=10.0)
    put(st, "faults-a", 4, 5, 20.0, violations=1)
    # 8 robots pair with the 8-robot baseline (30), never with the 4-robot one (40).
    put(st, "faults-a", 8, 1, 45.0)
    # faults-b: 90 against a censored baseline (100): -10, an upper bound.
    put(st, "faults-b", 4, 4, 90.0)
    # faults-c: censored on both sides: 0, no bound either way; no idle recorded.
    put(st, "faults-c", 4, 4, None, idle=None)


@pytest.fixture
def db(tmp_path: Path) -> Path:
    path = tmp_path / "r.sqlite"
    with ResultStore(path) as st:
        fill(st)
    return path


def lines_of(db: Path, **kw: Any) -> dict[tuple[str, int], RobustnessRow]:
    with ResultStore(db, readonly=True) as st:
        rows = st.rows()
    return {(ln.scenario, ln.robots): ln for ln in robustness_rows(rows, **kw)}


def test_every_column(db: Path) -> None:
    got = lines_of(db)
    assert list(got) == [("foraging", 4), ("foraging", 8), ("faults-a", 4), ("faults-a", 8),
                         ("faults-b", 4), ("faults-c", 4)]  # the baseline first
    base = got[("foraging", 4)]
    assert (base.baseline, base.runs, base.completed, base.rate) == (True, 4, 3, 0.75)
    assert (base.median_s, base.stalls, base.meets_criterion) == (55.0, 0, False)
    a = got[("faults-a", 4)]
    assert (a.baseline, a.runs, a.completed, a.violations) == (False, 4, 2, 3)
    assert (a.stalls, a.stalls_unknown) == (1, 0)
    # KM: 20, 70, two censored: 0.75, then 0.5 at 70 with no later event -> 70.
    assert a.median_s == 70.0
    assert (a.paired_median_s, a.paired_bound, a.seeds_paired) == (40.0, Bound.AT_LEAST, 3)
    a8 = got[("faults-a", 8)]
    assert (a8.paired_median_s, a8.paired_bound, a8.seeds_paired) == (15.0, Bound.EXACT, 1)
    assert a8.meets_criterion
    b = got[("faults-b", 4)]
    assert (b.paired_median_s, b.paired_bound, b.seeds_paired) == (-10.0, Bound.AT_MOST, 1)
    c = got[("faults-c", 4)]
    assert (c.completed, c.median_s, c.stalls, c.stalls_unknown) == (0, None, 0, 1)
    assert (c.paired_median_s, c.paired_bound) == (0.0, Bound.UNKNOWN)


def test_markdown_cells(db: Path) -> None:
    with ResultStore(db, readonly=True) as st:
        text = robustness_table(st.rows())
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in text.splitlines()]
    assert rows[0][-1] == "completes >= 95%" and "setting" not in rows[0]
    cells = {(r[0], r[1]): r[2:] for r in rows[2:]}
    assert cells[("foraging (baseline)", "4")] == ["4", "3", "75.0%", "0", "0", "55.0", "—",
                                                   "—", "not recorded", "no"]
    assert cells[("faults-a", "4")] == ["4", "2", "50.0%", "3", "1", "70.0", "at least 40.0",
                                        "3", "not recorded", "no"]
    assert cells[("faults-b", "4")][-4:] == ["at most -10.0", "1", "not recorded", "yes"]
    assert cells[("faults-c", "4")] == ["1", "0", "0.0%", "0", "0 (+1 unknown)", "> 100",
                                        "bounds unknown: 0.0", "1", "not recorded", "no"]


def test_partners_released(tmp_path: Path) -> None:
    """Partners of stopped robots: released over recorded, the longest wait;
    blank where no robot had a stopped partner; old runs said as such."""
    def rec(after: float | None) -> dict[str, Any]:
        return {"stopped": "r0", "partner": "r1", "at_s": 10.0, "after_s": after}

    with ResultStore(tmp_path / "r.sqlite") as st:
        put(st, "foraging", 4, 1, 50.0, release=[])
        put(st, "foraging", 4, 2, 50.0, release=[])
        put(st, "faults-s", 4, 1, 60.0, release=[rec(5.1)])
        put(st, "faults-s", 4, 2, None, release=[rec(5.25), rec(None)])
        put(st, "faults-old", 4, 1, 60.0)  # stored before partner_release existed
        put(st, "faults-mixed", 4, 1, 60.0, release=[rec(4.0)])
        put(st, "faults-mixed", 4, 2, 60.0)
        rows = st.rows()
    got = {ln.scenario: ln for ln in robustness_rows(rows)}
    s = got["faults-s"]
    assert (s.partners, s.released, s.release_max_s, s.release_unrecorded) == (3, 2, 5.25,
                                                                                False)
    text = robustness_table(rows)
    cells = {r[0]: r[-2] for r in ([c.strip() for c in line.strip("|").split("|")]
                                   for line in text.splitlines()[2:])}
    assert cells == {"foraging (baseline)": "—", "faults-s": "2/3, max 5.2 s",
                     "faults-old": "not recorded",
                     "faults-mixed": "1/1, max 4.0 s (+ runs not recorded)"}


def test_partner_release_mistyped(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.sqlite") as st:
        put(st, "foraging", 4, 1, 50.0, release=[{"after_s": "soon"}])
        rows = st.rows()
    with pytest.raises(RobustnessError, match="partner_release"):
        robustness_rows(rows)


def test_stall_threshold(db: Path) -> None:
    assert lines_of(db, stall_s=5.0)[("faults-a", 4)].stalls == 2  # idle 80 and 10
    assert lines_of(db, stall_s=80.0)[("faults-a", 4)].stalls == 0  # strictly more than S


def test_criterion_at_95_percent(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.sqlite") as st:
        for seed in range(1, 21):  # 19 of 20: 95%, meets it
            put(st, "foraging", 4, seed, None if seed == 1 else 50.0)
        for seed in range(1, 31):  # 28 of 30: 93.3%, does not
            put(st, "faults-x", 4, seed, None if seed <= 2 else 50.0)
        rows = st.rows()
    got = {ln.scenario: ln.meets_criterion for ln in robustness_rows(rows)}
    assert got == {"foraging": True, "faults-x": False}


def test_settings_never_pooled(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.sqlite") as st:
        put(st, "foraging", 4, 1, 40.0)
        put(st, "faults-a", 4, 1, 50.0)
        put(st, "faults-a", 4, 1, 90.0, strength=0.5)  # no baseline of strength 0.5
        put(st, "faults-a", 4, 1, 70.0, extra={"faults.stop.at": 5.0})  # pairs with {}
        rows = st.rows()
    lines = robustness_rows(rows)
    got = {ln.setting: (ln.paired_median_s, ln.seeds_paired) for ln in lines[1:]}
    assert got == {"focus on, strength 1": (10.0, 1), "focus on, strength 0.5": (None, 0),
                   "focus on, strength 1, faults.stop.at=5.0": (30.0, 1)}
    assert "| setting |" in robustness_table(rows)


def test_refusals(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.sqlite") as st:
        put(st, "faults-a", 4, 1, 50.0)
        put(st, "foraging", 4, 1, 40.0, code="k2")
        rows = st.rows()
    with pytest.raises(RobustnessError, match=r"2 code hashes.*k1 \(faults-a\); k2 "
                                              r"\(foraging\).*--code-hash"):
        robustness_rows(rows)
    with pytest.raises(RobustnessError, match=r"baseline scenario 'foraging'.*faults-a"):
        robustness_rows(rows, code_hash="k1")
    assert [ln.scenario for ln in robustness_rows(rows, code_hash="k2")] == ["foraging"]
    with pytest.raises(RobustnessError, match="did you mean 'foraging'"):
        robustness_rows(rows, code_hash="k2", baseline="foragin")
    with pytest.raises(RobustnessError, match="no runs in the results store"):
        robustness_rows([])
    other = [{**rows[1], "content_hash": "c-other", "seed": 2}, rows[1]]
    with pytest.raises(RobustnessError, match="'foraging' has runs of 2 content hashes"):
        robustness_rows(other)
    with pytest.raises(RobustnessError, match="lacks time_limit_s"):
        robustness_rows([{**rows[1], "time_limit_s": None}])
    for field, value in (("robots", "4"), ("seed", True), ("time_limit_s", 0.0),
                         ("completion_s", "soon"), ("violations", float("nan"))):
        with pytest.raises(RobustnessError, match=f"has {field} .*, not an? "):
            robustness_rows([{**rows[1], field: value}])


def test_cli(db: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "sub" / "robustness.md"
    assert main(["robustness", str(db), "-o", str(out), "--stall", "5"]) == 0
    with ResultStore(db, readonly=True) as st:
        assert out.read_text(encoding="utf-8") == robustness_table(st.rows(), stall_s=5.0)
    assert main(["robustness", str(db)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out}\n| scenario |")


@pytest.mark.parametrize(("argv", "status", "message"), [
    (["--baseline", "nothing"], 1, "no runs of the baseline scenario 'nothing'"),
    (["--code-hash", "zz"], 1, "no runs of code hash zz"),
    (["--stall", "inf"], 2, "--stall: must be a finite number of seconds > 0"),
])
def test_cli_errors(db: Path, argv: list[str], status: int, message: str,
                    capsys: pytest.CaptureFixture[str]) -> None:
    try:
        got = main(["robustness", str(db), *argv])
    except SystemExit as exc:  # argparse's usage errors
        got = int(str(exc.code))
    assert got == status
    assert message in capsys.readouterr().err


def test_cli_store_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["robustness", str(tmp_path / "missing.sqlite")]) == 2
    assert "no results store at" in capsys.readouterr().err
    empty = tmp_path / "empty.sqlite"
    ResultStore(empty).close()
    assert main(["robustness", str(empty)]) == 1
    assert "holds no runs" in capsys.readouterr().err
    mixed = tmp_path / "mixed.sqlite"
    with ResultStore(mixed) as st:
        put(st, "foraging", 4, 1, 40.0)
        put(st, "foraging", 4, 2, 40.0, code="k2")
    assert main(["robustness", str(mixed)]) == 1
    assert "pick one with --code-hash PREFIX" in capsys.readouterr().err
    assert main(["robustness", str(mixed), "--code-hash", "k2"]) == 0
