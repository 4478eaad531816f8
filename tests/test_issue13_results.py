"""Issue 13, "wrong or silent results": typed overrides, a store that is checked
when it is opened, the trace header's time limit, hash prefixes that match nothing.

Every test here failed before its fix. The sweeps are tiny (2-3 robots, a few
simulated seconds, in this process); the damaged stores are made with
:meth:`ResultStore.put`, without simulating anything.
"""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path
from typing import Any

import pytest

from mapfocus.cli import main
from mapfocus.experiments.bundle import bundle_scenario
from mapfocus.experiments.overrides import (
    RawValue,
    kind_of,
    parse_override,
    split_values,
)
from mapfocus.experiments.store import (
    APPLICATION_ID,
    ResultStore,
    RunKey,
    StoreError,
    params_key,
    provenance,
)
from mapfocus.experiments.sweep import plan, sweep

SCENARIO = str(Path(__file__).resolve().parents[1] / "scenarios" / "foraging.yaml")


def cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """``mapfocus ARGV`` in this process: (exit status, stdout, stderr)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def experiment(db: Path, *more: str, time_limit: str | None = "2") -> list[str]:
    limit = [] if time_limit is None else ["--time-limit", time_limit]
    return ["experiment", SCENARIO, "--team-sizes", "2", "--seeds", "1", *limit,
            "--workers", "1", "--quiet", "--db", str(db), *more]


# -- 1. --set / --vary typed by the parameter they set ------------------------------------

def test_a_word_for_a_list_parameter_is_a_one_element_list() -> None:
    assert parse_override("focus_exempt", "item") == ["item"]
    assert parse_override("focus_exempt", "robot,item") == ["item", "robot"]
    assert parse_override("focus_exempt", '["item"]') == ["item"]
    assert parse_override("focus_exempt", "[]") == parse_override("focus_exempt", "") == []
    assert split_values("item,robot") == ["item", "robot"]
    assert split_values("[item,robot],[]") == ["[item,robot]", "[]"]
    tasks = plan(bundle_scenario(SCENARIO), team_sizes=[2], seeds=[1],
                 vary={"focus_exempt": [RawValue(v) for v in split_values("item,[item,robot]")]})
    assert [t.params.extra["focus_exempt"] for t in tasks] == [["item"], ["item", "robot"]]


def test_numbers_are_read_as_the_scenario_file_reads_them() -> None:
    assert parse_override("compute_rate", "1e3") == 1000.0
    assert parse_override("items", "+3") == 3
    for name, text in (("compute_rate", "1_000"), ("items", "1_000"), ("items", "1e3"),
                       ("compute_rate", "0x10"), ("compute_rate", "nan"),
                       ("time_limit", "-inf"), ("focus_exempt", "[item")):
        with pytest.raises(ValueError, match=f"{name}="):
            parse_override(name, text)


def test_the_library_refuses_a_string_for_a_list_and_a_float_for_an_int() -> None:
    b = bundle_scenario(SCENARIO)
    with pytest.raises(ValueError, match="focus_exempt='item': expected a list of names"):
        plan(b, team_sizes=[2], seeds=[1], extra={"focus_exempt": "item"})
    with pytest.raises(ValueError, match=r"items=2\.5: expected an integer"):
        plan(b, team_sizes=[2], seeds=[1], extra={"items": 2.5})
    # 10 and 10.0 are one run, whatever the parameter.
    ten = plan(b, team_sizes=[2], seeds=[1], extra={"compute_rate": 10})
    assert ten[0].params.extra == {"compute_rate": 10.0}


@pytest.mark.parametrize(("args", "expected"), [
    (["--set", "items=lots"], "items=lots: expected an integer"),
    (["--set", "items=2.5"], "items=2.5: expected an integer"),
    (["--set", "compute_rate=[1,2]"], "compute_rate=[1,2]: expected a finite number"),
    (["--vary", "compute_rate=a,b"], "compute_rate=a: expected a finite number"),
    (["--set", "time_limit=inf"], "time_limit=inf: expected a finite number"),
    (["--set", "focus_exempt=gizmo"], "unknown object type 'gizmo'"),
    (["--vary", "focus_exempt=item,itme"], "did you mean 'item'?"),
    (["--dask", "banana"], "--dask: expected 'local' or a Dask scheduler address"),
    (["--dask", "tcp://host:99999"], "--dask: expected 'local'"),
])
def test_bad_override_values_are_refused_before_anything_runs(
        args: list[str], expected: str, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "r.sqlite"
    # --time-limit would override --set time_limit=
    argv = experiment(db, *args, time_limit=None if "time_limit" in args[1] else "2")
    code, _, err = cli(argv, capsys)
    assert code in (1, 2) and expected in err, err
    assert "internal error" not in err
    assert not db.exists()  # refused before the store was even opened


def test_an_ablation_is_run_as_asked_and_stored_as_a_list(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "r.sqlite"
    code, out, err = cli(experiment(db, "--vary", "focus_exempt=[],item"), capsys)
    assert code == 0, err
    assert "2 runs stored" in out
    with ResultStore(db) as st:
        rows = {tuple(r["extra"]["focus_exempt"]): r for r in st.rows()}
    assert set(rows) == {(), ("item",)}
    assert rows[("item",)]["focus_exempt"] == ["item"]  # not ["e", "i", "m", "t"]
    # Exempting the items from focus changes what robots do: another trace.
    assert rows[("item",)]["trace_sha256"] != rows[()]["trace_sha256"]


@pytest.mark.parametrize(("value", "expected"), [
    ("gizmo", "unknown object type 'gizmo' (declared object types: "),
    ("itme", "did you mean 'item'?"),
    ("item,", "--focus-exempt item,: expected object types"),
])
def test_run_refuses_object_types_the_rules_do_not_declare(
        value: str, expected: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(["run", SCENARIO, "--robots", "2", "--time-limit", "1", "--quiet",
                        "--focus-exempt", value], capsys)
    assert code == 2 and expected in err, err


class _FaultyScenario:
    """Stands for a scenario with a fault: it says its fault parameters' types."""

    def override_types(self) -> dict[str, Any]:
        return {"faults.cut.for": float, "faults.cut.robots": list[str],
                "faults.cut.any": int}


def test_parameters_the_scenario_declares_are_typed_too() -> None:
    sc = _FaultyScenario()
    assert kind_of("faults.cut.for", sc) == "float"
    assert parse_override("faults.cut.robots", "r1", sc) == ["r1"]
    assert parse_override("faults.cut.for", "30", sc) == 30.0
    with pytest.raises(ValueError, match=r"faults\.cut\.any=two: expected an integer"):
        parse_override("faults.cut.any", "two", sc)
    # Unknown to both: JSON if it parses, else the word, left to with_overrides.
    assert parse_override("faults.other.x", "0.5") == 0.5
    assert parse_override("faults.other.x", "word") == "word"


# -- 2. a damaged store is refused, with how to salvage it ---------------------------------

def _key(seed: int, content: str = "c0ffee" * 4) -> RunKey:
    return RunKey(content, "beef" * 8, params_key({"robots": 2, "seed": seed, "focus": "on",
                                                   "strength": 1.0, "extra": {}}))


def _store(path: Path, runs: int = 12) -> Path:
    """A store of ``runs`` made-up runs, big enough to span many pages."""
    prov = provenance(started=1.0e9, finished=1.0e9 + 1, task_wall_s=1.0)
    with ResultStore(path) as st:
        for seed in range(1, runs + 1):
            st.put(_key(seed), {"scenario": "foraging", "robots": 2, "seed": seed,
                                "focus": "on", "strength": 1.0, "delivered": 1,
                                "completion_s": 100.0 + seed, "first_delivery_s": 10.0,
                                "timed_out": False, "trace_sha256": f"{seed:064x}",
                                "padding": "x" * 3000}, prov)
    return path


def _overwrite(path: Path, at: int, data: bytes) -> None:
    with open(path, "r+b") as f:
        f.seek(at)
        f.write(data)


def _refused_everywhere(db: Path, expected: str, tmp_path: Path,
                        capsys: pytest.CaptureFixture[str], *, sweep: bool = False) -> None:
    """``report``, ``plot``, ``export`` (and ``experiment`` if ``sweep``, which
    plans a sweep first: slower) refuse ``db``, exit 1, and leave it as it was."""
    before = db.read_bytes()
    commands = [["report", str(db)], ["plot", str(db), "-o", str(tmp_path)],
                ["export", str(db), "-o", str(tmp_path / "export")]]
    for argv in [experiment(db)] * sweep + commands:
        code, out, err = cli(argv, capsys)
        assert code == 1, (argv[0], out, err)
        assert expected in err, (argv[0], err)
        assert "internal error" not in err
    assert db.read_bytes() == before  # nothing written to it
    assert not (tmp_path / "export").exists()


def test_a_store_overwritten_inside_is_refused(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    db = _store(tmp_path / "r.sqlite")
    _overwrite(db, db.stat().st_size // 2, b"\xff" * 3000)
    _refused_everywhere(db, "the results store is damaged", tmp_path, capsys, sweep=True)
    err = cli(["report", str(db)], capsys)[2]
    assert f"'mapfocus store salvage {db} NEW.sqlite'" in err


@pytest.mark.parametrize("damage", [
    "UPDATE runs SET summary = '{\"delivered\": 1' WHERE seed = 3",  # not JSON
    "UPDATE runs SET summary = CAST(x'7b22ff22' AS TEXT) WHERE seed = 3",  # not UTF-8
    "UPDATE runs SET provenance = '[]' WHERE seed = 3",  # JSON, not an object
    "UPDATE codes SET identity = 'nope'",
])
def test_rows_that_do_not_read_back_are_damage(damage: str, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    db = _store(tmp_path / "r.sqlite", runs=4)
    with ResultStore(db) as st:  # record a code identity, to damage it
        st.put(_key(99), {"scenario": "foraging"}, {}, code={"version": "1"})
    con = sqlite3.connect(db)
    con.execute(damage)
    con.commit()
    con.close()
    assert sqlite3.connect(db).execute("PRAGMA quick_check").fetchone()[0] == "ok"
    _refused_everywhere(db, "the results store is damaged", tmp_path, capsys)


# -- 3. only mapfocus's own stores; counts of what each sweep inserted ---------------------

def test_another_applications_database_is_left_alone(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "contacts.db"
    con = sqlite3.connect(db)
    con.execute("CREATE TABLE contacts (name TEXT, phone TEXT)")
    con.execute("INSERT INTO contacts VALUES ('ada', '123')")
    con.commit()
    con.close()
    _refused_everywhere(db, "a SQLite database of another application (tables: contacts)",
                        tmp_path, capsys, sweep=True)
    tables = sqlite3.connect(db).execute("SELECT name FROM sqlite_master").fetchall()
    assert tables == [("contacts",)]
    # One that says whose it is, by its application id, is refused by it.
    other = tmp_path / "other.db"
    con = sqlite3.connect(other)
    con.execute("PRAGMA application_id = 42")
    con.commit()
    con.close()
    with pytest.raises(StoreError, match="application_id 0x2a"):
        ResultStore(other)


def test_reading_commands_never_make_a_store(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    empty = tmp_path / "empty.sqlite"
    empty.touch()
    for argv in (["report", str(empty)], ["plot", str(empty), "-o", str(tmp_path)],
                 ["export", str(empty), "-o", str(tmp_path / "e")]):
        code, _, err = cli(argv, capsys)
        assert code == 1 and "an empty file, not a results store" in err, err
    assert empty.stat().st_size == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty.sqlite"]


def test_a_store_is_marked_as_one_and_old_stores_still_open(tmp_path: Path) -> None:
    db = _store(tmp_path / "r.sqlite", runs=1)
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    assert con.execute("PRAGMA user_version").fetchone()[0] == 1
    con.execute("PRAGMA application_id = 0")  # as stores made before it was set
    con.commit()
    con.close()
    with ResultStore(db, readonly=True) as st:
        assert len(st) == 1
        with pytest.raises(StoreError, match="read-only"):
            st.put(_key(2), {}, {})


@pytest.mark.parametrize(("change", "expected"), [
    ("UPDATE meta SET value = '2' WHERE key = 'schema_version'", "layout version 2"),
    ("DELETE FROM meta", "records no layout version"),
    ("ALTER TABLE runs DROP COLUMN stored_at", "its table 'runs' has the columns"),
])
def test_another_layout_is_a_clear_error(change: str, expected: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    db = _store(tmp_path / "r.sqlite", runs=2)
    con = sqlite3.connect(db)
    con.execute(change)
    con.commit()
    con.close()
    _refused_everywhere(db, expected, tmp_path, capsys)


def test_each_sweep_counts_the_runs_it_really_stored(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import mapfocus.experiments.sweep as sweep_module

    tasks = plan(bundle_scenario(SCENARIO), team_sizes=[2], seeds=[1, 2, 3, 4])
    db = tmp_path / "r.sqlite"
    other = ResultStore(db)  # a second sweep sharing the store

    def run_task(task: Any) -> dict[str, Any]:
        result = {"summary": {"scenario": "foraging", "seed": task.params.seed},
                  "provenance": {}}
        if task.params.seed % 2:  # the other sweep stores this one first
            assert other.put(task.key, result["summary"], result["provenance"])
        return result

    monkeypatch.setattr(sweep_module, "run_task", run_task)
    with ResultStore(db) as st:
        report = sweep(tasks, st, workers=1, progress=False)
        assert len(st) == 4
    other.close()
    assert (report.ran, report.stored_meanwhile, report.skipped) == (2, 2, 0)
    assert str(report).startswith("2 runs stored, 0 already stored, "
                                  "2 stored meanwhile by another sweep, 0 failed, of 4")


# -- 4. time limits that simulate nothing or never end -------------------------------------

@pytest.mark.parametrize("argv", [
    ["run", SCENARIO, "--time-limit", "0"], ["run", SCENARIO, "--time-limit", "-5"],
    ["run", SCENARIO, "--time-limit", "nan"], ["run", SCENARIO, "--time-limit", "inf"],
    ["run", SCENARIO, "--time-limit", "1e999"], ["demo", "--duration", "inf"],
    ["demo", "--duration", "0"], ["demo", "--duration", "nan"],
    ["experiment", SCENARIO, "--team-sizes", "2", "--seeds", "1", "--time-limit", "inf"],
])
def test_time_limits_must_be_finite_and_positive(argv: list[str],
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(argv, capsys)
    flag = "--duration" if argv[0] == "demo" else "--time-limit"
    assert code == 2
    assert f"argument {flag}: must be a finite number of seconds > 0" in err


# -- 5. a stored run can be checked again with `mapfocus run` ------------------------------

def test_a_stored_runs_trace_is_the_one_mapfocus_run_makes(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "r.sqlite"
    code, _, err = cli(["experiment", SCENARIO, "--team-sizes", "3", "--seeds", "1",
                        "--time-limit", "4", "--workers", "1", "--quiet", "--db", str(db)],
                       capsys)
    assert code == 0, err
    with ResultStore(db) as st:
        (stored,) = st.rows()
    out = tmp_path / "run"
    code, printed, err = cli(["run", SCENARIO, "--robots", "3", "--seed", "1", "--time-limit",
                              "4", "--json", "--quiet", "--out", str(out)], capsys)
    assert code == 0, err
    assert json.loads(printed)["trace_sha256"] == stored["trace_sha256"]
    with open(out / "trace.jsonl", encoding="utf-8") as f:
        header = json.loads(f.readline())
    assert header["type"] == "header" and header["time_limit"] == 4.0  # not the file's 1200


# -- 6. a hash prefix that matches nothing -------------------------------------------------

def test_a_hash_prefix_matching_nothing_is_an_error(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    db = _store(tmp_path / "r.sqlite", runs=2)
    out = tmp_path / "export"
    for argv in (["export", str(db), "-o", str(out), "--content-hash", "deadbeef"],
                 ["report", str(db), "--content-hash", "deadbeef"],
                 ["report", str(db), "--code-hash", "deadbeef"]):
        code, _, err = cli(argv, capsys)
        assert code == 1, err
        assert "hash deadbeef...; the store holds: content c0ffeec0ffeec0ff, code " in err
        assert "internal error" not in err
    assert not out.exists()
    code, _, err = cli(["export", str(db), "-o", str(out), "--content-hash", "c0f"], capsys)
    assert code == 0, err
    assert len((out / "runs.csv").read_text().splitlines()) == 3  # header and both runs
    assert os.path.exists(out / "runs.parquet")


# -- salvage: what a damaged store's message offers ----------------------------------------

def test_salvage_copies_the_runs_that_read_back(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    db = _store(tmp_path / "r.sqlite")
    with ResultStore(db) as st:
        good = {(r["seed"], r["trace_sha256"]) for r in st.rows()}
    con = sqlite3.connect(db)  # one row's text no longer decodes ...
    con.execute("UPDATE runs SET summary = CAST(x'7b22ff22' AS TEXT) WHERE seed = 3")
    con.commit()
    con.close()
    _overwrite(db, db.stat().st_size // 2, b"\x00" * 3000)  # ... and pages are gone
    before = db.read_bytes()
    new = tmp_path / "new.sqlite"
    code, out, err = cli(["store", "salvage", str(db), str(new)], capsys)
    assert code == 0, err
    assert db.read_bytes() == before  # only read
    with ResultStore(new, readonly=True) as st:
        saved = {(r["seed"], r["trace_sha256"]) for r in st.rows()}
        assert st.bundle("nope") is None
    assert saved < good and 3 not in {seed for seed, _ in saved}
    assert len(saved) >= 6  # read from both ends: only the destroyed pages' rows are lost
    assert out.startswith(f"{new}: {len(saved)} runs salvaged (")
    code, out, _ = cli(["store", "check", str(new)], capsys)
    assert code == 0 and f"sound, {len(saved)} runs" in out
    # The damaged one fails the same check; salvage never overwrites.
    assert cli(["store", "check", str(db)], capsys)[0] == 1
    code, _, err = cli(["store", "salvage", str(db), str(new)], capsys)
    assert code == 1 and "already exists" in err
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"\x00" * 8192)
    code, _, err = cli(["store", "salvage", str(junk), str(tmp_path / "n2.sqlite")], capsys)
    assert code == 1 and "nothing in it can be read" in err, err


FAULTS = Path(SCENARIO).with_name("foraging-faults.yaml")


@pytest.mark.skipif(not FAULTS.exists(), reason="no scenario with faults")
def test_fault_parameters_are_typed_by_the_scenario() -> None:
    tasks = plan(bundle_scenario(str(FAULTS)), team_sizes=[4], seeds=[1],
                 extra={"faults.cut.for": RawValue("30")},
                 vary={"faults.cut.halves": [RawValue("on")]})
    assert tasks[0].params.extra == {"faults.cut.for": 30.0, "faults.cut.halves": True}
    with pytest.raises(ValueError, match=r"faults\.cut\.for=lots: expected a finite number"):
        plan(bundle_scenario(str(FAULTS)), team_sizes=[4], seeds=[1],
             extra={"faults.cut.for": RawValue("lots")})
