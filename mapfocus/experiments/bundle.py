"""Scenario bundles: every file a scenario needs, as data.

A *bundle* is the text of the scenario file, of the rule files it names (the
scenario's own and any robot type's) and of everything those import,
recursively, each under its path relative to a common root folder. It is
what a run depends on besides the code, so

* its :attr:`Bundle.content_hash` keys stored results (change any imported
  file and the hash changes, so stale runs are never reused), and
* :meth:`Bundle.materialize` writes it out again anywhere, which is how a
  worker on another machine runs a scenario without a shared disk.

>>> import os, tempfile
>>> b = bundle_scenario("scenarios/foraging.yaml")
>>> b.scenario
'scenarios/foraging.yaml'
>>> sorted(b.files)  # doctest: +NORMALIZE_WHITESPACE
['behaviours/foraging.yaml', 'behaviours/recruit.yaml', 'rules/focus.yaml',
 'rules/foraging.yaml', 'rules/messages.yaml', 'scenarios/foraging.yaml']
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = b.materialize(tmp)
...     os.path.relpath(path, tmp), bundle_scenario(path).content_hash == b.content_hash
('scenarios/foraging.yaml', True)
"""

from __future__ import annotations

import hashlib
import json
import os
import posixpath
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from mapfocus.errors import MapFocusError

__all__ = ["Bundle", "BundleError", "bundle_scenario"]


class BundleError(MapFocusError, ValueError):
    """A bundle that cannot be built or written (unsafe or missing paths)."""


@dataclass(frozen=True)
class Bundle:
    """The files of a scenario: ``files`` maps POSIX paths relative to a
    common root to their text; ``scenario`` is the scenario file's key in it.

    Texts are kept exactly as on disk (line endings included), so a
    materialized bundle hashes to the same :attr:`content_hash`.
    """

    files: Mapping[str, str]
    scenario: str

    def __post_init__(self) -> None:
        # A private copy: the hash is cached, so the files must not change.
        object.__setattr__(self, "files", dict(self.files))
        for rel in self.files:
            _check_relpath(rel)
        if self.scenario not in self.files:
            raise BundleError(f"the scenario {self.scenario!r} is not among the bundle's files")

    @cached_property
    def content_hash(self) -> str:
        """SHA-256 (hex) of the scenario's key and the sorted ``(relpath,
        text)`` pairs, in canonical JSON: equal for equal contents, whatever
        folder they were read from."""
        doc = {"scenario": self.scenario, "files": sorted(self.files.items())}
        text = json.dumps(doc, ensure_ascii=False, separators=(",", ":"))
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    def materialize(self, directory: str | os.PathLike[str]) -> Path:
        """Write every file below ``directory`` (created if needed) and return
        the path of the scenario file there, ready for
        :func:`~mapfocus.lang.scenario.load_scenario`."""
        root = Path(directory)
        for rel, text in self.files.items():
            target = root.joinpath(*rel.split("/"))
            target.parent.mkdir(parents=True, exist_ok=True)
            # newline="" writes the text as read: no line-ending translation.
            with open(target, "w", encoding="utf-8", newline="") as f:
                f.write(text)
        return root.joinpath(*self.scenario.split("/"))


def _check_relpath(rel: str) -> None:
    # Bundles may come from elsewhere (a remote client): never write outside
    # the folder they are materialized in.
    parts = rel.split("/")
    if (not rel or rel.startswith("/") or "\\" in rel or ":" in parts[0]
            or any(p in ("", ".", "..") for p in parts)):
        raise BundleError(f"unsafe path in a bundle: {rel!r} (relative POSIX paths "
                          "without '.' or '..' components only)")


def scenario_files(path: str | os.PathLike[str]) -> list[str]:
    """Absolute paths of the scenario file and of every rule and behaviour
    file it needs (its rule files and all they import), scenario first.

    Raises :class:`~mapfocus.errors.ConfigError` if the scenario or a rule
    file is invalid.
    """
    from mapfocus.lang.rules import load_rules
    from mapfocus.lang.scenario import load_scenario

    scenario = load_scenario(path)
    out = [os.path.abspath(os.fspath(path))]
    rule_files = {scenario.rules, *(t.rules for t in scenario.robot_types.values()
                                    if t.rules is not None)}
    for rules_path in sorted(rule_files):
        # RuleSet.files holds the file itself and every file it imported,
        # recursively, as the loader resolved them (lexically normalised).
        for name in load_rules(rules_path).files:
            absolute = os.path.abspath(name)
            if absolute not in out:
                out.append(absolute)
    return out


def bundle_scenario(path: str | os.PathLike[str]) -> Bundle:
    """Read the scenario at ``path`` and every file it needs into a
    :class:`Bundle`, keyed relative to the deepest folder holding them all.

    The files are found by loading the scenario and its rule sets (so an
    invalid scenario raises :class:`~mapfocus.errors.ConfigError`).
    """
    names = scenario_files(path)
    root = os.path.commonpath([os.path.dirname(n) for n in names])
    files: dict[str, str] = {}
    for name in names:
        rel = Path(os.path.relpath(name, root)).as_posix()
        with open(name, encoding="utf-8", newline="") as f:
            files[posixpath.normpath(rel)] = f.read()
    return Bundle(files, Path(os.path.relpath(names[0], root)).as_posix())
