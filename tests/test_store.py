"""The SQLite results store: keys, rows, provenance, durability and export."""

from __future__ import annotations

import csv
import json
import shutil
import sqlite3
from pathlib import Path
from typing import Any

import pytest

from mapfocus.experiments.store import (
    PROVENANCE_FIELDS,
    ResultStore,
    RunKey,
    StoreError,
    code_hash,
    code_identity,
    comparable,
    export,
    params_key,
    provenance,
    sources_sha256,
)

PACKAGE = Path(__file__).resolve().parents[1] / "mapfocus"


def key(content: str = "c1", code: str = "k1", **params: Any) -> RunKey:
    p = {"robots": 2, "seed": 1, "focus": "on", "strength": 1.0, "extra": {}, **params}
    return RunKey(content, code, params_key(p))


def summary(**fields: Any) -> dict[str, Any]:
    return {"scenario": "foraging", "robots": 2, "seed": 1, "focus": "on", "strength": 1.0,
            "delivered": 1, "first_delivery_s": 12.5, "completion_s": None, "timed_out": True,
            "trace_sha256": "ab" * 32, "wall_s": 0.5, **fields}


def prov() -> dict[str, Any]:
    return provenance(started=1.0e9, finished=1.0e9 + 1, task_wall_s=1.0)


def test_put_has_and_rows(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.sqlite") as st:
        k = key()
        assert not st.has(k) and len(st) == 0
        assert st.put(k, summary(), prov())
        assert st.has(k) and len(st) == 1
        [row] = st.rows()
    assert row["content_hash"] == "c1" and row["code_hash"] == "k1"
    assert (row["robots"], row["seed"], row["focus"], row["extra"]) == (2, 1, "on", {})
    assert row["first_delivery_s"] == 12.5 and row["completion_s"] is None
    assert row["timed_out"] is True
    assert row["started_at"] == "2001-09-09T01:46:40.000+00:00"
    assert set(PROVENANCE_FIELDS) <= set(row)
    assert {"numpy", "pymunk", "py_trees"} <= set(row["libraries"])


def test_a_stored_run_is_not_stored_twice(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.sqlite") as st:
        assert st.put(key(), summary(delivered=1), prov())
        assert not st.put(key(), summary(delivered=9), prov())  # e.g. a concurrent sweep
        assert [r["delivered"] for r in st.rows()] == [1]


def test_code_content_and_params_make_different_keys(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.sqlite") as st:
        st.put(key(), summary(), prov())
        for other in (key(code="k2"), key(content="c2"), key(seed=2),
                      key(extra={"time_limit": 20.0})):
            assert not st.has(other)
            st.put(other, summary(), prov())
        assert len(st) == 5
        # Parameters written in another order are the same key.
        same = RunKey("c1", "k1", params_key({"extra": {}, "strength": 1.0, "focus": "on",
                                               "seed": 1, "robots": 2}))
        assert st.has(same)
        assert {r["content_hash"] for r in st.rows(content_hash="c2")} == {"c2"}
        assert len(st.rows(content_hash="c1")) == 4
        assert len(st.rows(content_hash="c1", code_hash="k2")) == 1
        groups = {(g["content_hash"], g["code_hash"]): g["runs"] for g in st.groups()}
    assert groups == {("c1", "k1"): 3, ("c1", "k2"): 1, ("c2", "k1"): 1}


def test_summary_fields_unknown_to_the_store_are_kept(tmp_path: Path) -> None:
    with ResultStore(tmp_path / "r.sqlite") as st:
        st.put(key(), summary(compute_rate=50.0, some_new_field={"a": [1, 2]}), prov())
        [row] = st.rows()
    assert row["compute_rate"] == 50.0 and row["some_new_field"] == {"a": [1, 2]}


def test_comparable_drops_exactly_the_provenance() -> None:
    row = {**summary(), **prov(), "content_hash": "c"}
    kept = comparable(row)
    assert not set(kept) & set(PROVENANCE_FIELDS)
    assert set(row) - set(kept) == set(PROVENANCE_FIELDS)
    assert kept["trace_sha256"] == row["trace_sha256"]


def test_code_hash_follows_the_sources(tmp_path: Path) -> None:
    copy = tmp_path / "mapfocus"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = sources_sha256(copy)
    assert before == sources_sha256(copy)
    (copy / "sim" / "run.py").write_text((copy / "sim" / "run.py").read_text() + "\n# changed\n")
    assert sources_sha256(copy) != before
    ident = code_identity()
    assert set(ident) == {"version", "commit", "dirty", "sources_sha256"}
    assert code_hash() == code_hash(ident)
    for change in ({"sources_sha256": "0" * 64}, {"commit": "f" * 40},
                   {"dirty": not ident["dirty"]}, {"version": "99"}):
        assert code_hash({**ident, **change}) != code_hash(ident)


def test_bundle_and_code_are_recorded_once(tmp_path: Path) -> None:
    from mapfocus.experiments.bundle import bundle_scenario

    b = bundle_scenario(PACKAGE.parent / "scenarios" / "foraging.yaml")
    k = RunKey(b.content_hash, code_hash(), key().params_key)
    with ResultStore(tmp_path / "r.sqlite") as st:
        st.put(k, summary(), prov(), bundle=b, code=code_identity())
        assert st.bundle(b.content_hash) == b
        assert st.code(code_hash()) == code_identity()
        assert st.bundle("nope") is None and st.code("nope") is None


def test_the_file_is_wal_and_reopens(tmp_path: Path) -> None:
    path = tmp_path / "r.sqlite"
    with ResultStore(path) as st:
        st.put(key(), summary(), prov())
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    db.close()
    with ResultStore(path) as st:
        assert st.has(key()) and st.check() == "ok"


def test_bad_files_are_clear_errors(tmp_path: Path) -> None:
    junk = tmp_path / "junk.sqlite"
    junk.write_text("not a database, just text " * 100)
    with pytest.raises(StoreError, match="cannot open"):
        ResultStore(junk)
    newer = tmp_path / "newer.sqlite"
    ResultStore(newer).close()
    db = sqlite3.connect(newer)
    db.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    db.commit()
    db.close()
    with pytest.raises(StoreError, match="layout version 99"):
        ResultStore(newer)


def test_export_writes_csv_and_typed_parquet(tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    with ResultStore(tmp_path / "r.sqlite") as st:
        st.put(key(), summary(), prov())
        st.put(key(seed=2, extra={"time_limit": 5.0}), summary(seed=2, first_delivery_s=None),
               prov())
        paths = export(st, tmp_path / "out")
    assert [p.name for p in paths] == ["runs.csv", "runs.parquet"]
    with open(paths[0], newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["seed"] for r in rows] == ["1", "2"]
    assert json.loads(rows[1]["extra"]) == {"time_limit": 5.0}
    assert rows[1]["first_delivery_s"] == ""
    table = pq.read_table(paths[1])
    assert table.column_names[:4] == ["content_hash", "code_hash", "scenario", "robots"]
    assert str(table.schema.field("first_delivery_s").type) == "double"
    assert str(table.schema.field("completion_s").type) == "double"  # all null, still typed
    assert str(table.schema.field("timed_out").type) == "bool"
    assert table.column("first_delivery_s").to_pylist() == [12.5, None]
