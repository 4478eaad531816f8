"""Every sweep in results/ was declared before it ran (issue 16, Acceptance).

docs/experiments.md declares each sweep's store with a line
``**Store:** `results/.../results.sqlite` ``. For every such store that the
repository holds, git must show that

* the commit that first contains the declaration is an ancestor of, and not
  the same as, the commit that added the store, and
* every stored row's ``started_at`` is later than the declaring commit's
  committer time.

The stores made before this rule (issue 16) are listed in :data:`LEGACY` with
the reason; any other store under results/ must be declared. The checker is
tested on a throw-away repository too, in the right and in the wrong order,
so that a test of the real history that finds nothing wrong is known to be
able to find something.
"""

from __future__ import annotations

import re
import sqlite3
import subprocess
from datetime import datetime
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = "docs/experiments.md"
DECLARATION = re.compile(r"^\*\*Store:\*\* `(results/[^`]+\.sqlite)`", re.MULTILINE)

#: Stores made before issue 16 asked for declarations by commit; their tests
#: were fixed in docs/experiments.md in prose ("Statistics, fixed in advance",
#: "Faults and robustness") before they ran, but not with a Store line.
LEGACY = {
    "results/faults.sqlite": "the robustness table of issue 13",
    "results/faults-stopped.sqlite": "the robustness table of issue 13 at 2400 s",
}


def _git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True,
                          text=True).stdout.strip()


def declared_stores(text: str) -> list[str]:
    """The store paths declared in a docs/experiments.md text."""
    return DECLARATION.findall(text)


def check_store(repo: Path, store: str, *, doc: str = DOC) -> list[str]:
    """What is wrong with ``store``'s provenance in ``repo`` (empty: nothing)."""
    line = f"**Store:** `{store}`"
    declaring = _git(repo, "log", "--reverse", "--format=%H %cI", "-S", line, "--", doc)
    if not declaring:
        return [f"{store}: no commit declares it in {doc}"]
    decl, decl_time = declaring.splitlines()[0].split()
    added = _git(repo, "log", "--reverse", "--diff-filter=A", "--format=%H", "--", store)
    if not added:
        return [f"{store}: not committed"]
    add = added.splitlines()[0]
    problems = []
    if add == decl:
        problems.append(f"{store}: declared in the same commit that adds it ({add[:10]})")
    elif subprocess.run(["git", "-C", str(repo), "merge-base", "--is-ancestor", decl, add],
                        check=False).returncode != 0:
        problems.append(f"{store}: the declaring commit {decl[:10]} does not precede the "
                        f"commit {add[:10]} that adds it")
    declared_at = datetime.fromisoformat(decl_time)
    with sqlite3.connect(f"file:{repo / store}?mode=ro", uri=True) as db:
        rows = db.execute("SELECT started_at FROM runs").fetchall()
    if not rows:
        problems.append(f"{store}: holds no rows")
    early = [s for (s,) in rows if datetime.fromisoformat(s) <= declared_at]
    if early:
        problems.append(f"{store}: {len(early)} row(s) started at or before the declaring "
                        f"commit ({decl_time}), the first at {min(early)}")
    return problems


def test_every_committed_store_was_declared_before_it_ran() -> None:
    if _git(ROOT, "rev-parse", "--is-shallow-repository") == "true":
        pytest.fail("a shallow clone: the declaring commits are not in its history "
                    "(clone the whole repository)")
    tracked = [p for p in _git(ROOT, "ls-files", "results").splitlines()
               if p.endswith(".sqlite")]
    declared = declared_stores((ROOT / DOC).read_text(encoding="utf-8"))
    undeclared = [p for p in tracked if p not in declared and p not in LEGACY]
    assert not undeclared, f"stores with no **Store:** line in {DOC}: {undeclared}"
    problems = [msg for p in tracked if p in declared for msg in check_store(ROOT, p)]
    assert not problems, "\n".join(problems)


# -- the checker itself, on throw-away histories -----------------------------------

def _store(path: Path, started: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE runs (started_at TEXT)")
        db.execute("INSERT INTO runs VALUES (?)", (started,))


def _repo(tmp_path: Path) -> Path:
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "config", "user.email", "t@example.org")
    _git(tmp_path, "config", "user.name", "t")
    (tmp_path / "docs").mkdir()
    return tmp_path


def _commit(repo: Path, when: str, *paths: str) -> None:
    _git(repo, "add", *paths)
    subprocess.run(["git", "-C", str(repo), "commit", "-q", "-m", "x"], check=True,
                   env={"GIT_COMMITTER_DATE": when, "GIT_AUTHOR_DATE": when,
                        "PATH": "/usr/bin:/bin", "HOME": str(repo)})


STORE = "results/s/results.sqlite"


def test_checker_accepts_a_declaration_then_a_later_sweep(tmp_path: Path) -> None:
    repo = _repo(tmp_path)
    (repo / DOC).write_text(f"# x\n\n**Store:** `{STORE}`\n", encoding="utf-8")
    _commit(repo, "2026-01-01T10:00:00+00:00", DOC)
    _store(repo / STORE, "2026-01-01T10:05:00.000+00:00")
    _commit(repo, "2026-01-01T12:00:00+00:00", STORE)
    assert declared_stores((repo / DOC).read_text(encoding="utf-8")) == [STORE]
    assert check_store(repo, STORE) == []


def test_checker_finds_a_declaration_made_with_or_after_the_store(tmp_path: Path) -> None:
    repo = _repo(tmp_path)
    _store(repo / STORE, "2026-01-01T09:00:00.000+00:00")
    (repo / DOC).write_text(f"**Store:** `{STORE}`\n", encoding="utf-8")
    _commit(repo, "2026-01-01T10:00:00+00:00", DOC, STORE)
    problems = check_store(repo, STORE)
    assert any("same commit" in p for p in problems)
    assert any("started at or before" in p for p in problems)


def test_checker_finds_rows_older_than_the_declaration(tmp_path: Path) -> None:
    repo = _repo(tmp_path)
    (repo / DOC).write_text("# nothing yet\n", encoding="utf-8")
    _commit(repo, "2026-01-01T08:00:00+00:00", DOC)
    _store(repo / STORE, "2026-01-01T09:00:00.000+00:00")  # ran before it was declared
    (repo / DOC).write_text(f"**Store:** `{STORE}`\n", encoding="utf-8")
    _commit(repo, "2026-01-01T10:00:00+00:00", DOC)
    _commit(repo, "2026-01-01T11:00:00+00:00", STORE)
    assert check_store(repo, STORE) == [
        f"{STORE}: 1 row(s) started at or before the declaring commit "
        "(2026-01-01T10:00:00+00:00), the first at 2026-01-01T09:00:00.000+00:00"]


def test_checker_finds_an_undeclared_store(tmp_path: Path) -> None:
    repo = _repo(tmp_path)
    (repo / DOC).write_text("# x\n", encoding="utf-8")
    _store(repo / STORE, "2026-01-01T09:00:00.000+00:00")
    _commit(repo, "2026-01-01T10:00:00+00:00", DOC, STORE)
    assert check_store(repo, STORE) == [f"{STORE}: no commit declares it in {DOC}"]
