"""Scripted, instrumented leaves for behaviour-tree tests (stock and lean).

A scripted leaf returns, on its i-th ``update()``, ``script[i]`` (the last
entry repeats once the script is used up) and records every lifecycle call
in a shared :class:`Journal` as ``name.call(...)`` strings:

>>> from py_trees.common import Status
>>> journal = Journal()
>>> leaf = ScriptedLeaf("a", [Status.RUNNING, Status.SUCCESS], journal)
>>> leaf.tick_once(); leaf.tick_once(); leaf.tick_once()
>>> journal.calls
['a.initialise()', 'a.update()=RUNNING', 'a.update()=SUCCESS', 'a.terminate(RUNNING->SUCCESS)', 'a.initialise()', 'a.update()=SUCCESS', 'a.terminate(SUCCESS->SUCCESS)']
>>> journal.of("a")[:2]
['initialise()', 'update()=RUNNING']

:func:`leaf_factory` builds them from spec leaves for :func:`mapfocus.bt.build.build_tree`.
Import this file from a test module with ``sys.path`` set to this directory.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import py_trees
from py_trees.common import Status

from mapfocus.bt.lean import LeanBehaviour
from mapfocus.lang.treespec import Leaf


class Journal:
    """Lifecycle calls of all leaves of a tree, in call order."""

    def __init__(self) -> None:
        self.calls: list[str] = []

    def record(self, name: str, call: str) -> None:
        self.calls.append(f"{name}.{call}")

    def of(self, name: str) -> list[str]:
        """The calls of one leaf, without its name."""
        prefix = name + "."
        return [c[len(prefix):] for c in self.calls if c.startswith(prefix)]

    def count(self, call: str) -> int:
        return self.calls.count(call)


class _Script:
    """What both leaf classes share (mixed in before the py_trees base)."""

    status: Status
    name: str

    def _configure(self, script: Sequence[Status], journal: Journal) -> None:
        if not script:
            raise ValueError("a script needs at least one status")
        self.script, self.journal, self.updates = list(script), journal, 0

    def initialise(self) -> None:
        self.journal.record(self.name, "initialise()")

    def update(self) -> Status:
        status = self.script[min(self.updates, len(self.script) - 1)]
        self.updates += 1
        self.journal.record(self.name, f"update()={status.name}")
        return status

    def terminate(self, new_status: Status) -> None:
        self.journal.record(self.name, f"terminate({self.status.name}->{new_status.name})")


class ScriptedLeaf(_Script, py_trees.behaviour.Behaviour):
    """A stock py_trees behaviour playing ``script``."""

    def __init__(self, name: str, script: Sequence[Status], journal: Journal) -> None:
        super().__init__(name)
        self._configure(script, journal)


class LeanScriptedLeaf(_Script, LeanBehaviour):
    """The same, on :class:`mapfocus.bt.lean.LeanBehaviour`."""

    def __init__(self, name: str, script: Sequence[Status], journal: Journal) -> None:
        super().__init__(name)
        self._configure(script, journal)


def leaf_factory(scripts: Mapping[str, Sequence[Status]], journal: Journal, *,
                 lean: bool) -> Callable[[Leaf], py_trees.behaviour.Behaviour]:
    """``make_leaf`` for build_tree: each leaf plays ``scripts[leaf.name]``."""
    cls = LeanScriptedLeaf if lean else ScriptedLeaf

    def make_leaf(leaf: Leaf) -> py_trees.behaviour.Behaviour:
        return cls(leaf.name, scripts[leaf.name], journal)

    return make_leaf


def parse_script(text: str) -> list[Status]:
    """``"F F S R"`` -> statuses (S, F, R, I for SUCCESS/FAILURE/RUNNING/INVALID).

    >>> [s.name for s in parse_script("S R")]
    ['SUCCESS', 'RUNNING']
    """
    letters = {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING,
               "I": Status.INVALID}
    return [letters[c] for c in text.split()]
