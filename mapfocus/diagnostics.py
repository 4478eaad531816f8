"""Located diagnostics: ``path:line:col: error[code]: message``.

Every check in mapfocus reports through :class:`Diagnostics`, which collects
all problems of a run at once (up to a cap) instead of stopping at the first,
in the style of actionlint and pre-commit::

    >>> sink = Diagnostics()
    >>> sink.error(Mark("rules/a.yaml", 3, 5), "unknown-key", "unknown key 'radus'",
    ...            hint="did you mean 'radius'?", key_path="focus.item.radus")
    >>> print(sink.items[0].format())  # doctest: +NORMALIZE_WHITESPACE
    rules/a.yaml:3:5: error[unknown-key]: unknown key 'radus' (at focus.item.radus);
        did you mean 'radius'?
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, Literal

__all__ = ["DEFAULT_CAP", "Diagnostic", "Diagnostics", "Mark", "Severity", "did_you_mean"]

Severity = Literal["error", "warning"]

#: How many diagnostics one run collects before it stops recording.
DEFAULT_CAP = 200


@dataclass(frozen=True, order=True)
class Mark:
    """A position in a source file; ``line`` and ``col`` are 1-based."""

    path: str
    line: int = 1
    col: int = 1

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.col}"


@dataclass(frozen=True)
class Diagnostic:
    """One problem found in a file, with its position and a stable code."""

    mark: Mark
    code: str
    message: str
    severity: Severity = "error"
    key_path: str | None = None
    hint: str | None = None

    def format(self) -> str:
        """Render as ``path:line:col: severity[code]: message``."""
        text = f"{self.mark}: {self.severity}[{self.code}]: {self.message}"
        if self.key_path:
            text += f" (at {self.key_path})"
        if self.hint:
            text += f"; {self.hint}"
        return text

    def to_json(self) -> dict[str, Any]:
        """A plain dict for ``--format json``."""
        return {
            "path": self.mark.path,
            "line": self.mark.line,
            "col": self.mark.col,
            "severity": self.severity,
            "code": self.code,
            "message": self.message,
            "key_path": self.key_path,
            "hint": self.hint,
        }


@dataclass
class Diagnostics:
    """A collector of diagnostics, capped so a broken file cannot flood output."""

    cap: int = DEFAULT_CAP
    items: list[Diagnostic] = field(default_factory=list)
    dropped: int = 0

    def add(self, diagnostic: Diagnostic) -> None:
        """Record ``diagnostic`` unless the cap is reached (then count it)."""
        if len(self.items) >= self.cap:
            self.dropped += 1
        else:
            self.items.append(diagnostic)

    def error(
        self,
        mark: Mark,
        code: str,
        message: str,
        *,
        hint: str | None = None,
        key_path: str | None = None,
    ) -> None:
        """Record an error."""
        self.add(Diagnostic(mark, code, message, "error", key_path, hint))

    def warning(
        self,
        mark: Mark,
        code: str,
        message: str,
        *,
        hint: str | None = None,
        key_path: str | None = None,
    ) -> None:
        """Record a warning (does not make a file invalid)."""
        self.add(Diagnostic(mark, code, message, "warning", key_path, hint))

    def extend(self, diagnostics: Iterable[Diagnostic]) -> None:
        for d in diagnostics:
            self.add(d)

    @property
    def has_errors(self) -> bool:
        return any(d.severity == "error" for d in self.items) or self.dropped > 0

    def sorted(self) -> list[Diagnostic]:
        """Diagnostics in file, line, column order (stable for equal marks)."""
        return sorted(self.items, key=lambda d: d.mark)


def did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    """A ``did you mean 'x'?`` hint for a misspelled ``name``, or None.

    >>> did_you_mean("radus", ["radius", "fov", "ttl"])
    "did you mean 'radius'?"
    >>> did_you_mean("zzz", ["radius"]) is None
    True
    """
    matches = difflib.get_close_matches(name, sorted(set(candidates)), n=1, cutoff=0.6)
    return f"did you mean '{matches[0]}'?" if matches else None
