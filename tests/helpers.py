"""Helpers shared by the test modules: golden files and the real ``mapfocus`` process.

pytest puts ``tests/`` on ``sys.path`` (the test files are not a package),
so a test module imports this one as ``helpers``.

A golden file holds the expected output of a corpus of cases, one block per
case, under a header of ``#`` comments that says how to regenerate it::

    # Expected diagnostics of tests/data/..., one line each; regenerate with
    # MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_....py -k corpus

    == case-a.yaml
    case-a.yaml:3:1: error[...]: ...

    == case-b.yaml

A case with no line (``case-b.yaml``) expects no output at all. With
``MAPFOCUS_UPDATE_GOLDEN=1`` in the environment the file is first rewritten
from what the code produces now; review the diff before committing it.

>>> import tempfile
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = Path(tmp) / "expected.txt"
...     _ = path.write_text("# a header\\n\\n== a\\nline 1\\nline 2\\n\\n== b\\n")
...     golden = golden_file(path, ["# a header"], ["a", "b"], lambda case: [case])
...     golden()
{'a': ['line 1', 'line 2'], 'b': []}
"""

from __future__ import annotations

import functools
import os
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import FrameType

__all__ = ["UPDATE_GOLDEN", "HangError", "alarm", "golden_file", "parse_golden", "run_cli"]

#: Set this environment variable to ``1`` to rewrite golden files from the code.
UPDATE_GOLDEN = "MAPFOCUS_UPDATE_GOLDEN"


def parse_golden(text: str) -> dict[str, list[str]]:
    """The expected lines of each case of a golden file's ``text``.

    >>> parse_golden("# header\\n\\n== x.yaml\\nx.yaml:1:1: error\\n")
    {'x.yaml': ['x.yaml:1:1: error']}
    """
    expected: dict[str, list[str]] = {}
    current: list[str] = []
    for line in text.splitlines():
        if line.startswith("== "):
            current = expected.setdefault(line[3:], [])
        elif line and not line.startswith("#"):
            current.append(line)
    return expected


def golden_file(path: Path, header: Sequence[str], cases: Sequence[str],
                lines: Callable[[str], list[str]]) -> Callable[[], dict[str, list[str]]]:
    """A function returning the expected lines by case, read once from ``path``.

    ``lines(case)`` is what the code produces for ``case`` now: it is called
    only when :data:`UPDATE_GOLDEN` is ``1``, to rewrite the file (``header``
    first, then the ``cases`` in the order given) before it is read.
    """

    @functools.cache
    def golden() -> dict[str, list[str]]:
        if os.environ.get(UPDATE_GOLDEN) == "1":
            body: list[str] = []
            for case in cases:
                body += ["", f"== {case}", *lines(case)]
            path.write_text("\n".join([*header, *body]) + "\n", encoding="utf-8")
        return parse_golden(path.read_text(encoding="utf-8"))

    return golden


def rule_file_diagnostics(corpus: Path, case: str) -> list[str]:
    """Every diagnostic ``check_rules`` gives for the rule file ``corpus/case``,
    sorted and formatted, with paths relative to ``corpus``: one corpus
    case's lines in a golden file."""
    from mapfocus.diagnostics import Diagnostics
    from mapfocus.lang.rules import check_rules

    sink = Diagnostics()
    check_rules(corpus / case, sink)
    prefix = f"{corpus}/"
    return [d.format().replace(prefix, "") for d in sink.sorted()]


@dataclass(frozen=True)
class RuleCorpus:
    """A folder of wrong rule files (``tests/data/NAME``), one mistake each, and
    their golden diagnostics (``expected.txt`` there)."""

    folder: Path
    cases: list[str]
    golden: Callable[[], dict[str, list[str]]]

    def diagnostics(self, case: str) -> list[str]:
        return rule_file_diagnostics(self.folder, case)


def rule_corpus(name: str, test_file: str) -> RuleCorpus:
    """The corpus ``tests/data/NAME``, whose golden file ``test_file`` keeps."""
    folder = Path(__file__).parent / "data" / name
    cases = sorted(p.name for p in folder.glob("*.yaml"))
    header = [
        f"# Expected output of validating each file of tests/data/{name} on its own",
        "# (Diagnostic.format(), paths relative to that folder); regenerate with",
        f"# MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest {test_file} -k golden",
    ]
    return RuleCorpus(folder, cases, golden_file(
        folder / "expected.txt", header, cases, lambda case: rule_file_diagnostics(folder, case)))


def run_cli(*args: str, cwd: Path, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    """Run ``python -m mapfocus.cli ARGS`` in ``cwd``, a real process: its exit
    status, stdout and stderr as the user sees them (never raises on failure)."""
    return subprocess.run([sys.executable, "-m", "mapfocus.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, check=False)


class HangError(Exception):
    """The alarm went off: what ran under :func:`alarm` did not finish in time."""


@contextmanager
def alarm(seconds: int) -> Iterator[None]:
    """Raise :class:`HangError` in the block if it runs longer than ``seconds``
    (SIGALRM: the main thread only, as pytest runs tests)."""
    def ring(signum: int, frame: FrameType | None) -> None:
        raise HangError(f"no answer in {seconds} s")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
