"""The results store: one SQLite file holding the summary of every run.

Each run is stored under a :class:`RunKey` of three parts, so that a result
is reused only when everything it depends on is the same:

``content_hash``
    :attr:`mapfocus.experiments.bundle.Bundle.content_hash`: the scenario file, its rule
    files and everything they import.
``code_hash``
    :func:`code_hash`: mapfocus's version, git commit, dirty flag and the
    SHA-256 of the package's source files, so a code change never reuses
    stale runs.
``params_key``
    :func:`params_key`: the run's parameters (team size, seed, focus,
    strength and a JSON dict of any other overrides) as canonical JSON.

With each run's summary (the dict of ``mapfocus run --json``, kept whole as
JSON so fields added later are kept too, and copied into typed columns for
the known ones) the store records its *provenance*: where, when and on what
it ran. Provenance fields, named in :data:`PROVENANCE_FIELDS`, are excluded
when results are compared (:func:`comparable`): a run's result depends on
its key, not on where, when or in what order it ran.

Durability: the database is in WAL mode with ``synchronous=FULL`` and every
run is stored in its own transaction, so a process killed at any moment
(``kill -9`` included) loses at most the runs not yet stored and never
leaves a partial row or a corrupt file.

>>> import tempfile, os
>>> with tempfile.TemporaryDirectory() as tmp, ResultStore(os.path.join(tmp, "r.sqlite")) as st:
...     key = RunKey("c0ffee", "deadbeef", params_key({"robots": 2, "seed": 1}))
...     st.has(key), st.put(key, {"delivered": 3, "wall_s": 1.5}, {"host": "h"}), st.has(key)
...     [(r["robots"], r["delivered"], r["host"]) for r in st.rows()]
(False, True, True)
[(2, 3, 'h')]
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
import socket
import sqlite3
import subprocess
import time
from collections.abc import Iterator, Mapping
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from types import TracebackType
from typing import Any, NamedTuple

from mapfocus.errors import MapFocusError

__all__ = [
    "APPLICATION_ID",
    "PROVENANCE_FIELDS",
    "SCHEMA_VERSION",
    "SUMMARY_COLUMNS",
    "ResultStore",
    "RunKey",
    "Salvaged",
    "StoreError",
    "code_hash",
    "code_identity",
    "comparable",
    "params_key",
    "provenance",
    "salvage",
]

#: Version of the database layout; a store of another version is refused.
SCHEMA_VERSION = 1

#: Fields that say where, when and on what a run ran, not what it produced:
#: excluded when stored results are compared (:func:`comparable`).
#: ``wall_s`` is the summary's simulation wall time, ``task_wall_s`` the
#: whole task's (unpacking the bundle and loading the rules included).
PROVENANCE_FIELDS: tuple[str, ...] = (
    "wall_s", "task_wall_s", "host", "pid", "worker", "platform", "python",
    "libraries", "started_at", "finished_at",
)

#: Summary fields copied into typed columns (for SQL queries); the whole
#: summary is also kept as JSON, so fields not listed here are not lost.
SUMMARY_COLUMNS: dict[str, str] = {
    "scenario": "TEXT", "pucks": "INTEGER", "delivered": "INTEGER",
    "first_delivery_s": "REAL", "completion_s": "REAL", "sim_time_s": "REAL",
    "wall_s": "REAL", "timed_out": "INTEGER", "messages": "INTEGER",
    "behaviour_switches": "INTEGER", "violations": "INTEGER", "trace_sha256": "TEXT",
    "steps": "INTEGER", "time_limit_s": "REAL", "compute_rate": "REAL", "ablation": "TEXT",
    "decision_work": "INTEGER",
}

#: Libraries whose versions are recorded with every run.
LIBRARIES = ("mapfocus", "numpy", "pymunk", "py_trees", "PyYAML", "networkx")

_PROVENANCE_COLUMNS = {"host": "TEXT", "platform": "TEXT", "python": "TEXT",
                       "started_at": "TEXT", "finished_at": "TEXT", "task_wall_s": "REAL"}


class StoreError(MapFocusError):
    """A results database that cannot be opened or used."""


class RunKey(NamedTuple):
    """What a stored run is keyed by (see the module's docstring)."""

    content_hash: str
    code_hash: str
    params_key: str


def params_key(params: Mapping[str, Any]) -> str:
    """Canonical JSON of a run's parameters (sorted keys, no spaces): equal
    parameters give equal keys whatever the order they were written in.

    >>> params_key({"seed": 1, "robots": 2, "extra": {"time_limit": 20.0}})
    '{"extra":{"time_limit":20.0},"robots":2,"seed":1}'
    """
    return json.dumps(params, sort_keys=True, separators=(",", ":"), allow_nan=False)


def comparable(row: Mapping[str, Any]) -> dict[str, Any]:
    """``row`` without its :data:`PROVENANCE_FIELDS`: what must be equal for
    two runs of the same key, wherever and whenever they ran."""
    return {k: v for k, v in row.items() if k not in PROVENANCE_FIELDS}


# -- code identity ---------------------------------------------------------------

_PACKAGE_DIR = Path(__file__).resolve().parents[1]  # the whole mapfocus package


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(_PACKAGE_DIR), *args], capture_output=True,
                              text=True, timeout=10, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def sources_sha256(package_dir: str | os.PathLike[str] = _PACKAGE_DIR) -> str:
    """SHA-256 over the paths and bytes of every file of the package
    (sources and data; caches skipped), in sorted order."""
    root = Path(package_dir)
    sha = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file()
                       and "__pycache__" not in p.parts and p.suffix not in (".pyc", ".pyo")):
        rel = path.relative_to(root).as_posix().encode()
        data = path.read_bytes()
        sha.update(b"%d:%s%d:" % (len(rel), rel, len(data)))
        sha.update(data)
    return sha.hexdigest()


@functools.cache
def code_identity() -> dict[str, Any]:
    """The code that runs: mapfocus's ``version``, the git ``commit`` and
    ``dirty`` flag (uncommitted or untracked changes under the package
    folder; both None outside a git checkout) and ``sources_sha256`` (see
    :func:`sources_sha256`). Computed once per process."""
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--", str(_PACKAGE_DIR)) if commit else None
    return {"version": _version("mapfocus"), "commit": commit,
            "dirty": None if status is None else bool(status),
            "sources_sha256": sources_sha256()}


def code_hash(identity: Mapping[str, Any] | None = None) -> str:
    """SHA-256 (hex) of :func:`code_identity` (or of ``identity``)."""
    doc = code_identity() if identity is None else identity
    return hashlib.sha256(params_key(doc).encode()).hexdigest()


def _version(dist: str) -> str | None:
    try:
        return version(dist)
    except PackageNotFoundError:
        return None


def provenance(*, started: float, finished: float, task_wall_s: float,
               worker: str | None = None) -> dict[str, Any]:
    """The provenance of a run in this process: host, pid, worker, platform,
    python and library versions, and UTC timestamps (ISO 8601) from the
    ``time.time()`` values ``started`` and ``finished``."""
    return {
        "host": socket.gethostname(), "pid": os.getpid(), "worker": worker,
        "platform": platform.platform(), "python": platform.python_version(),
        "libraries": {name: _version(name) for name in LIBRARIES},
        "started_at": _iso(started), "finished_at": _iso(finished),
        "task_wall_s": round(task_wall_s, 3),
    }


def _iso(t: float) -> str:
    return datetime.fromtimestamp(t, UTC).isoformat(timespec="milliseconds")


# -- the store -------------------------------------------------------------------

def _schema() -> list[str]:
    summary_cols = "".join(f",\n    {name} {kind}" for name, kind in SUMMARY_COLUMNS.items())
    prov_cols = "".join(f",\n    {name} {kind}" for name, kind in _PROVENANCE_COLUMNS.items())
    return [
        "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
        # What a content hash stands for: the bundle itself, kept once.
        "CREATE TABLE IF NOT EXISTS bundles (content_hash TEXT PRIMARY KEY, "
        "scenario TEXT NOT NULL, files TEXT NOT NULL)",
        # What a code hash stands for: version, commit, dirty, sources.
        "CREATE TABLE IF NOT EXISTS codes (code_hash TEXT PRIMARY KEY, "
        "identity TEXT NOT NULL)",
        f"""CREATE TABLE IF NOT EXISTS runs (
    content_hash TEXT NOT NULL,
    code_hash TEXT NOT NULL,
    params_key TEXT NOT NULL,
    robots INTEGER,
    seed INTEGER,
    focus TEXT,
    strength REAL,
    extra TEXT NOT NULL{summary_cols}{prov_cols},
    summary TEXT NOT NULL,
    provenance TEXT NOT NULL,
    stored_at TEXT NOT NULL,
    PRIMARY KEY (content_hash, code_hash, params_key)
) WITHOUT ROWID""",
    ]


#: ``PRAGMA application_id`` of a results store ("MFRS" in ASCII), written
#: when a store is made: a SQLite file of another application is told apart
#: before anything is written to it.
APPLICATION_ID = 0x4D465253

#: The tables of a store and their columns (checked when a store is opened).
_TABLES: dict[str, tuple[str, ...]] = {
    "meta": ("key", "value"),
    "bundles": ("content_hash", "scenario", "files"),
    "codes": ("code_hash", "identity"),
    "runs": ("content_hash", "code_hash", "params_key", "robots", "seed", "focus", "strength",
             "extra", *SUMMARY_COLUMNS, *_PROVENANCE_COLUMNS, "summary", "provenance",
             "stored_at"),
}


def _salvage_hint(path: Path) -> str:
    # Not `sqlite3 .recover`: the sqlite3 3.40 shell fails on these stores
    # (WITHOUT ROWID tables), sound ones included.
    return (f"Salvage: 'mapfocus store salvage {path} NEW.sqlite' copies the runs still "
            "readable into a new store")


class ResultStore:
    """A results database at ``path`` (created if missing).

    ``timeout`` is how long (s) a write waits for another process holding
    the database (several sweeps may share one store). Use it as a context
    manager, or call :meth:`close`.

    Opening checks the file (:meth:`verify`, a :class:`StoreError` saying
    what is wrong and how to salvage it): it must be a results store (or a
    new or empty file, which becomes one), never another application's
    SQLite file; of this layout version; sound to SQLite (``PRAGMA
    quick_check``); and every row must read back (text that decodes, JSON
    that parses to what the store wrote). With ``readonly=True`` (``report``,
    ``plot``, ``export``) nothing is ever written: a missing, empty or
    foreign file is refused instead of becoming a store.
    """

    def __init__(self, path: str | os.PathLike[str], *, timeout: float = 60.0,
                 readonly: bool = False) -> None:
        self.path = Path(path)
        self.readonly = readonly
        if readonly and not self.path.is_file():
            raise StoreError(f"{self.path}: no results store there")
        if readonly and self.path.stat().st_size == 0:
            raise StoreError(f"{self.path}: an empty file, not a results store (write one "
                             "with 'mapfocus experiment --db')")
        try:
            self._db = self._connect(timeout)
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: cannot open the results store: {exc}") from None
        try:
            self._open()
        except BaseException:
            self._db.close()
            raise

    def _connect(self, timeout: float) -> sqlite3.Connection:
        # A file this process may not write is opened read-only (a store on
        # read-only media can still be reported on); otherwise a plain
        # connection, which leaves no -wal/-shm files behind when it closes.
        uri = self.path.resolve().as_uri()
        writable = not self.path.exists() or os.access(self.path, os.W_OK)
        # isolation_level=None: transactions are explicit (BEGIN IMMEDIATE).
        db = sqlite3.connect(uri if writable else uri + "?mode=ro", uri=True,
                             timeout=timeout, isolation_level=None)
        db.row_factory = sqlite3.Row
        return db

    def _open(self) -> None:
        try:
            fresh = self._identify()
            if fresh and self.readonly:
                raise StoreError(f"{self.path}: an empty SQLite database, not a results store")
            if not fresh:
                self._check_version()
                self.verify()
            if not self.readonly:
                self._prepare(fresh)
        except sqlite3.OperationalError as exc:  # locked, unreadable, ...
            raise StoreError(f"{self.path}: cannot open the results store: {exc}") from None
        except sqlite3.DatabaseError as exc:
            if "not a database" in str(exc):  # not SQLite at all (or its header is gone)
                raise StoreError(f"{self.path}: cannot open the results store: {exc} (not "
                                 "a SQLite file, or its first page is destroyed)") from None
            raise StoreError(f"{self.path}: the results store is damaged (SQLite: {exc}); "
                             f"nothing was read or written. {_salvage_hint(self.path)}") from None

    def _identify(self) -> bool:
        """True if the file is new or an empty database (it may become a
        store); None of the checks writes. A :class:`StoreError` for a file
        of another application."""
        app_id = int(self._db.execute("PRAGMA application_id").fetchone()[0])
        tables = sorted(r[0] for r in self._db.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'"))
        if app_id == APPLICATION_ID:
            return False
        if app_id == 0 and not tables:
            return True
        # Stores written before the application id was set are known by
        # their tables (the meta table's version is checked next).
        if app_id == 0 and set(_TABLES) <= set(tables):
            return False
        owner = f"application_id {app_id:#x}" if app_id else (
            "tables: " + ", ".join(tables[:8]) + (", ..." if len(tables) > 8 else ""))
        raise StoreError(f"{self.path}: a SQLite database of another application ({owner}), "
                         "not a mapfocus results store; nothing was written to it: give a "
                         "new file (e.g. --db results.sqlite)")

    def _check_version(self) -> None:
        row = self._db.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
        if row is None:
            raise StoreError(f"{self.path}: the results store records no layout version "
                             f"(damaged, or not written by mapfocus). "
                             f"{_salvage_hint(self.path)}")
        found = row[0]
        if found != str(SCHEMA_VERSION):
            raise StoreError(f"{self.path}: results store of layout version {found}; this "
                             f"mapfocus reads version {SCHEMA_VERSION}")

    def _prepare(self, fresh: bool) -> None:
        mode = self._db.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if mode.lower() != "wal":
            raise StoreError(f"{self.path}: the database refused WAL mode (journal: {mode})")
        # FULL: a committed run survives a power cut too, not only kill -9;
        # one fsync per run is nothing next to a run's seconds.
        self._db.execute("PRAGMA synchronous=FULL")
        with self._transaction():
            for statement in _schema():
                self._db.execute(statement)
            self._db.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)",
                             (str(SCHEMA_VERSION),))
            self._db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            self._db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")

    def verify(self) -> None:
        """Check the whole store; a :class:`StoreError` that says what is
        wrong and how to salvage the rest if any of it is.

        SQLite's ``PRAGMA quick_check`` (the file's structure: O(size), a few
        ms for thousands of runs), the tables' columns, then every row read
        back: keys and JSON columns must decode and parse to what
        :meth:`put` wrote.
        """
        problems = [str(r[0]) for r in self._db.execute("PRAGMA quick_check")]
        if problems != ["ok"]:
            detail = "; ".join(" ".join(p.split()) for p in problems[:3])
            raise StoreError(f"{self.path}: the results store is damaged (SQLite: {detail}); "
                             f"nothing was read or written. {_salvage_hint(self.path)}")
        for table, columns in _TABLES.items():
            found = tuple(r[1] for r in self._db.execute(f"PRAGMA table_info({table})"))
            if set(found) != set(columns):
                raise StoreError(f"{self.path}: its table '{table}' has the columns "
                                 f"{', '.join(found) or '(none)'}, not those of a version "
                                 f"{SCHEMA_VERSION} results store")
        for where, problem in self._bad_rows():
            raise StoreError(f"{self.path}: the results store is damaged: {where}: {problem}; "
                             f"nothing was read or written. {_salvage_hint(self.path)}")

    def _bad_rows(self) -> Iterator[tuple[str, str]]:
        """(where, what) of every row that does not read back."""
        cur = self._db.execute("SELECT content_hash, code_hash, params_key, extra, summary, "
                               "provenance FROM runs")
        n = 0
        while True:
            try:
                r = cur.fetchone()
            except sqlite3.Error as exc:  # e.g. text that is not UTF-8 any more
                yield f"the run after row {n}", str(exc).split(" with text")[0]
                return
            if r is None:
                break
            n += 1
            problem = _run_row_problem(r)
            if problem is not None:
                yield f"run {n} ({str(r[0])[:16]}..., {str(r[2])[:60]})", problem
        for table, cols in (("bundles", ("files",)), ("codes", ("identity",))):
            try:
                for r in self._db.execute(f"SELECT {', '.join(cols)} FROM {table}"):
                    if any(not isinstance(_loads(v), dict) for v in r):
                        yield f"table {table}", "a row that is not a JSON object"
            except sqlite3.Error as exc:
                yield f"table {table}", str(exc).split(" with text")[0]

    # -- plumbing

    def _transaction(self) -> Any:
        db = self._db

        class _Tx:
            def __enter__(self) -> None:
                # IMMEDIATE takes the write lock at once, so two writers wait
                # for each other instead of failing on upgrade.
                db.execute("BEGIN IMMEDIATE")

            def __exit__(self, exc_type: type[BaseException] | None, *rest: object) -> None:
                db.execute("COMMIT" if exc_type is None else "ROLLBACK")
        return _Tx()

    def close(self) -> None:
        """Close the database (stored runs are already durable)."""
        self._db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # -- writing

    def has(self, key: RunKey) -> bool:
        """Whether a run of ``key`` is stored."""
        return self._db.execute(
            "SELECT 1 FROM runs WHERE content_hash = ? AND code_hash = ? AND params_key = ?",
            tuple(key)).fetchone() is not None

    def put(self, key: RunKey, summary: Mapping[str, Any], provenance: Mapping[str, Any], *,
            bundle: Any = None, code: Mapping[str, Any] | None = None) -> bool:
        """Store one run in its own transaction; False (and nothing changed)
        if ``key`` was stored already, e.g. by a concurrent sweep.

        ``summary`` is the run's summary dict, ``provenance`` what
        :func:`provenance` returns. ``bundle`` (a
        :class:`~mapfocus.experiments.bundle.Bundle`) and ``code`` (a
        :func:`code_identity` dict) are recorded once per hash, so the store
        says what its hashes stand for.
        """
        if self.readonly:
            raise StoreError(f"{self.path}: opened read-only; cannot store a run")
        params = json.loads(key.params_key)
        extra = params.get("extra", {})
        row: dict[str, Any] = {
            "content_hash": key.content_hash, "code_hash": key.code_hash,
            "params_key": key.params_key, "robots": params.get("robots"),
            "seed": params.get("seed"), "focus": params.get("focus"),
            "strength": params.get("strength"), "extra": params_key(extra),
            **{name: _sql_value(summary.get(name)) for name in SUMMARY_COLUMNS},
            **{name: provenance.get(name) for name in _PROVENANCE_COLUMNS},
            "summary": json.dumps(dict(summary), sort_keys=True),
            "provenance": json.dumps(dict(provenance), sort_keys=True),
            "stored_at": _iso(time.time()),
        }
        names = ", ".join(row)
        marks = ", ".join("?" * len(row))
        try:
            with self._transaction():
                if bundle is not None:
                    self._db.execute("INSERT OR IGNORE INTO bundles VALUES (?, ?, ?)",
                                     (bundle.content_hash, bundle.scenario,
                                      json.dumps(dict(bundle.files), sort_keys=True)))
                if code is not None:
                    self._db.execute("INSERT OR IGNORE INTO codes VALUES (?, ?)",
                                     (key.code_hash, params_key(code)))
                cur = self._db.execute(
                    f"INSERT OR IGNORE INTO runs ({names}) VALUES ({marks})", tuple(row.values()))
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: cannot store a run: {exc}") from None
        return cur.rowcount == 1

    # -- reading

    def rows(self, content_hash: str | None = None,
             code_hash: str | None = None) -> list[dict[str, Any]]:
        """Every stored run (or those of one content and/or code hash) as a
        flat dict: ``content_hash``, ``code_hash``, the parameters
        (``robots``, ``seed``, ``focus``, ``strength``, ``extra`` a dict),
        every summary field, then the provenance fields. Sorted by content
        hash, code hash, then parameters.

        Runs of different content hashes are different experiments: group
        by ``content_hash`` (see :meth:`groups`) before comparing anything.
        """
        return list(self.iter_rows(content_hash, code_hash))

    def iter_rows(self, content_hash: str | None = None,
                  code_hash: str | None = None) -> Iterator[dict[str, Any]]:
        """Like :meth:`rows`, one at a time."""
        where, args = _where(content_hash, code_hash)
        cur = self._db.execute(
            f"SELECT content_hash, code_hash, params_key, summary, provenance FROM runs{where} "
            "ORDER BY content_hash, code_hash, robots, seed, focus, strength, params_key", args)
        for r in cur:
            params = json.loads(r["params_key"])
            out: dict[str, Any] = {"content_hash": r["content_hash"], "code_hash": r["code_hash"],
                                   **params}
            out.setdefault("extra", {})
            out.update(json.loads(r["summary"]))
            out.update(json.loads(r["provenance"]))
            yield out

    def groups(self) -> list[dict[str, Any]]:
        """The experiments present: one dict per (content hash, code hash)
        with ``scenario``, ``runs`` and ``first_stored`` / ``last_stored``."""
        cur = self._db.execute(
            "SELECT content_hash, code_hash, min(scenario) AS scenario, count(*) AS runs, "
            "min(stored_at) AS first_stored, max(stored_at) AS last_stored FROM runs "
            "GROUP BY content_hash, code_hash ORDER BY first_stored")
        return [dict(r) for r in cur]

    def bundle(self, content_hash: str) -> Any:
        """The :class:`~mapfocus.experiments.bundle.Bundle` a content hash stands for
        (None if it was not recorded)."""
        from mapfocus.experiments.bundle import Bundle

        r = self._db.execute("SELECT scenario, files FROM bundles WHERE content_hash = ?",
                             (content_hash,)).fetchone()
        return None if r is None else Bundle(json.loads(r["files"]), r["scenario"])

    def code(self, code_hash: str) -> dict[str, Any] | None:
        """The :func:`code_identity` a code hash stands for (None if not recorded)."""
        r = self._db.execute("SELECT identity FROM codes WHERE code_hash = ?",
                             (code_hash,)).fetchone()
        return None if r is None else dict(json.loads(r["identity"]))

    def match_hashes(self, content_hash: str | None = None,
                     code_hash: str | None = None) -> list[dict[str, Any]]:
        """The :meth:`groups` whose hashes start with the prefixes given (None:
        any); a :class:`StoreError` naming the prefixes and the hashes the
        store holds if no group matches, so a mistyped hash is never an
        empty result.

        >>> import tempfile, os
        >>> tmp = tempfile.TemporaryDirectory()
        >>> st = ResultStore(os.path.join(tmp.name, "r.sqlite"))
        >>> st.put(RunKey("c0ffee", "beef", params_key({})), {"scenario": "s"}, {})
        True
        >>> [g["runs"] for g in st.match_hashes("c0f")]
        [1]
        >>> st.match_hashes("dead")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        mapfocus.experiments.store.StoreError: no runs of content hash dead...; the store ...
        >>> st.close(); tmp.cleanup()
        """
        groups = self.groups()
        found = [g for g in groups
                 if (content_hash is None or str(g["content_hash"]).startswith(content_hash))
                 and (code_hash is None or str(g["code_hash"]).startswith(code_hash))]
        if found:
            return found
        asked = " and ".join(f"{what} hash {prefix}..." for what, prefix in
                             (("content", content_hash), ("code", code_hash)) if prefix is not None)
        held = "; ".join(f"content {str(g['content_hash'])[:16]}, code {str(g['code_hash'])[:16]}"
                         f" ({g['scenario']}, {g['runs']} runs)" for g in groups[:10])
        raise StoreError(f"no runs of {asked}; the store holds: {held or 'no runs'}")

    def __len__(self) -> int:
        return int(self._db.execute("SELECT count(*) FROM runs").fetchone()[0])

    def check(self) -> str:
        """SQLite's ``PRAGMA integrity_check``: ``'ok'`` for a sound file."""
        return str(self._db.execute("PRAGMA integrity_check").fetchone()[0])


def _where(content_hash: str | None, code_hash: str | None) -> tuple[str, tuple[str, ...]]:
    conds, args = [], []
    if content_hash is not None:
        conds.append("content_hash = ?")
        args.append(content_hash)
    if code_hash is not None:
        conds.append("code_hash = ?")
        args.append(code_hash)
    return (" WHERE " + " AND ".join(conds) if conds else ""), tuple(args)


def _loads(text: Any) -> Any:
    """``text`` parsed as JSON; None for anything that is not JSON text."""
    if not isinstance(text, str):
        return None
    try:
        return json.loads(text)
    except ValueError:
        return None


def _run_row_problem(r: Any) -> str | None:
    """What is wrong with a ``runs`` row (its key columns and JSON), or None."""
    if not all(isinstance(r[i], str) and r[i] for i in range(3)):
        return "a key that is not text"
    for i, name in ((2, "params_key"), (3, "extra"), (4, "summary"), (5, "provenance")):
        if not isinstance(_loads(r[i]), dict):
            return f"its {name} is not a JSON object"
    return None


def _sql_value(v: Any) -> Any:
    if isinstance(v, bool):
        return int(v)
    if v is None or isinstance(v, int | float | str):
        return v
    return json.dumps(v, sort_keys=True)



# -- salvage ---------------------------------------------------------------------

class Salvaged(NamedTuple):
    """What :func:`salvage` copied: ``runs``, ``bundles`` and ``codes`` rows,
    and ``lost``, the rows seen that did not read back (a lower bound: rows
    on a destroyed page are not even seen)."""

    runs: int
    bundles: int
    codes: int
    lost: int


_KEYS = {"runs": ("content_hash", "code_hash", "params_key"), "bundles": ("content_hash",),
         "codes": ("code_hash",)}
_JSON_COLUMNS = {"runs": ("params_key", "extra", "summary", "provenance"),
                 "bundles": ("files",), "codes": ("identity",)}


def salvage(source: str | os.PathLike[str], target: str | os.PathLike[str]) -> Salvaged:
    """Copy every row of the damaged store ``source`` that still reads back
    whole (text that decodes, JSON objects where the store writes them)
    into a new store ``target``, which must not exist; ``source`` is only
    read. Rows are read in key order, then from the other end, so a
    destroyed page in the middle loses only the rows on it. The new store is
    checked like any store when it is opened.
    """
    src, dst = Path(source), Path(target)
    if not src.is_file():
        raise StoreError(f"{src}: no such file to salvage")
    if dst.exists():
        raise StoreError(f"{dst}: already exists; salvage writes a new store")
    try:
        con = sqlite3.connect(src.resolve().as_uri() + "?mode=ro", uri=True)
    except sqlite3.Error as exc:
        raise StoreError(f"{src}: cannot be read at all: {exc}") from None
    con.text_factory = bytes  # decoded here, row by row: one bad text loses one row
    try:
        con.execute("SELECT name FROM sqlite_master").fetchall()
    except sqlite3.Error as exc:  # not SQLite, or its first page is gone
        con.close()
        raise StoreError(f"{src}: nothing in it can be read: {exc}") from None
    try:
        tables = {table: _salvage_table(con, table) for table in _KEYS}
    finally:
        con.close()
    lost = sum(bad for _, bad in tables.values())
    with ResultStore(dst) as store:
        with store._transaction():
            for table, (rows, _) in tables.items():
                for row in rows:
                    names = ", ".join(row)
                    store._db.execute(f"INSERT OR IGNORE INTO {table} ({names}) VALUES "
                                      f"({', '.join('?' * len(row))})", tuple(row.values()))
        store.verify()
    return Salvaged(len(tables["runs"][0]), len(tables["bundles"][0]), len(tables["codes"][0]),
                    lost)


def _salvage_table(con: sqlite3.Connection, table: str) -> tuple[list[dict[str, Any]], int]:
    """The rows of ``table`` that read back whole, and how many did not."""
    try:
        found = [r[1].decode() for r in con.execute(f"PRAGMA table_info({table})")]
    except sqlite3.Error:
        return [], 0
    columns = [c for c in _TABLES[table] if c in found]
    if not set(_KEYS[table]) <= set(columns):
        return [], 0
    rows: dict[tuple[Any, ...], dict[str, Any]] = {}
    bad: set[tuple[Any, ...]] = set()
    for direction in ("ASC", "DESC"):
        query = (f"SELECT {', '.join(columns)} FROM {table} ORDER BY "
                 + ", ".join(f"{k} {direction}" for k in _KEYS[table]))
        try:
            for raw in con.execute(query):
                key = tuple(raw[columns.index(k)] for k in _KEYS[table])
                row = _decoded(dict(zip(columns, raw, strict=True)), table)
                if row is None:
                    bad.add(key)
                else:
                    rows.setdefault(key, row)
        except sqlite3.Error:  # a destroyed page: go on from the other end
            continue
    return list(rows.values()), len(bad - set(rows))


def _decoded(raw: dict[str, Any], table: str) -> dict[str, Any] | None:
    """``raw`` with its texts decoded, or None if one does not decode or a
    JSON column is not a JSON object."""
    row: dict[str, Any] = {}
    for name, value in raw.items():
        if isinstance(value, bytes):
            try:
                value = value.decode("utf-8")
            except UnicodeDecodeError:
                return None
        row[name] = value
    if any(not isinstance(row.get(k), str) or not row[k] for k in _KEYS[table]):
        return None
    if any(not isinstance(_loads(row.get(c)), dict) for c in _JSON_COLUMNS[table]):
        return None
    return row


# -- export ----------------------------------------------------------------------

#: The columns an export starts with; every other field follows in first-seen order.
LEADING_COLUMNS = ("content_hash", "code_hash", "scenario", "robots", "seed", "focus",
                   "strength", "extra")


def export(store: ResultStore, directory: str | os.PathLike[str], *,
           content_hash: str | None = None, formats: tuple[str, ...] = ("csv", "parquet"),
           name: str = "runs") -> list[Path]:
    """Write the store's rows (those whose content hash starts with
    ``content_hash`` if given: a :class:`StoreError` before anything is
    written if none does) to ``directory/runs.csv`` and
    ``directory/runs.parquet``; returns the paths.

    One row per run, the columns of :meth:`ResultStore.rows`; dict and list
    values (``extra``, ``libraries``, ...) are written as JSON text. Each row
    keeps its ``content_hash``: group by it before comparing runs. Parquet
    columns are typed (int64, float64, bool, string; nulls kept), so
    ``pandas.read_parquet`` gives numbers, not text.
    """
    hashes = None if content_hash is None else {
        g["content_hash"] for g in store.match_hashes(content_hash)}  # before any file
    rows = [{k: (json.dumps(v, sort_keys=True) if isinstance(v, dict | list) else v)
             for k, v in r.items()} for r in store.iter_rows()
            if hashes is None or r["content_hash"] in hashes]
    columns = [c for c in LEADING_COLUMNS if any(c in r for r in rows)]
    for r in rows:
        columns.extend(k for k in r if k not in columns)
    out_dir = Path(directory)
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for fmt in formats:
        path = out_dir / f"{name}.{fmt}"
        if fmt == "csv":
            _write_csv(path, columns, rows)
        elif fmt == "parquet":
            _write_parquet(path, columns, rows)
        else:
            raise ValueError(f"unknown export format {fmt!r} (csv, parquet)")
        written.append(path)
    return written


def _write_csv(path: Path, columns: list[str], rows: list[dict[str, Any]]) -> None:
    import csv

    with open(path, "w", encoding="utf-8", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns, restval="", lineterminator="\n")
        writer.writeheader()
        for r in rows:
            writer.writerow({k: ("" if v is None else v) for k, v in r.items()})


_SQL_KINDS = {"REAL": "float64", "INTEGER": "int64", "TEXT": "string"}
#: Arrow types of columns that may be all null in an export (e.g. no run
#: completed): typed from what the field holds when it is not null.
_KNOWN_KINDS = {**{k: _SQL_KINDS[v] for k, v in SUMMARY_COLUMNS.items()},
                "timed_out": "bool", "robots": "int64", "seed": "int64", "strength": "float64",
                "task_wall_s": "float64", "pid": "int64"}


def _column_kind(name: str, values: list[Any]) -> str:
    kinds = {type(v) for v in values if v is not None}
    if not kinds:
        return _KNOWN_KINDS.get(name, "string")
    if kinds == {bool}:
        return "bool"
    if kinds == {int}:
        return "int64"
    if kinds <= {int, float}:
        return "float64"
    return "string"


def _write_parquet(path: Path, columns: list[str], rows: list[dict[str, Any]]) -> None:
    import importlib

    pa: Any = importlib.import_module("pyarrow")  # Any: no type hints for mypy --strict
    pq: Any = importlib.import_module("pyarrow.parquet")
    arrays, fields = [], []
    for c in columns:
        values = [r.get(c) for r in rows]
        kind = _column_kind(c, values)
        if kind == "string":
            values = [None if v is None else v if isinstance(v, str) else json.dumps(v)
                      for v in values]
        elif kind == "float64":
            values = [None if v is None else float(v) for v in values]
        typ = {"bool": pa.bool_(), "int64": pa.int64(), "float64": pa.float64(),
               "string": pa.string()}[kind]
        arrays.append(pa.array(values, type=typ))
        fields.append(pa.field(c, typ))
    pq.write_table(pa.Table.from_arrays(arrays, schema=pa.schema(fields)), path)
