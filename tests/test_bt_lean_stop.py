"""Compiled interrupts: a preempted lean subtree is stopped as py_trees stops it.

The lean compiler unrolls ``stop(INVALID)`` through lean composites and
decorators (see ``_Compiler.stopper``). These tests journal every
``terminate(new_status)`` and compare the journal and the statuses with the
same tree built from py_trees' own classes, also after a child list in the
stopped subtree was edited (the generated stop must hand over to the node's
own ``stop()``).
"""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.common import ParallelPolicy, Status

from mapfocus.bt import lean

Journal = list[str]


def _leaf_class(base: type) -> type:
    class Scripted(base):  # type: ignore[misc, valid-type]
        def __init__(self, name: str, script: list[Status], journal: Journal) -> None:
            super().__init__(name)
            self.script, self.journal, self.i = script, journal, 0

        def update(self) -> Status:
            status: Status = self.script[min(self.i, len(self.script) - 1)]
            self.i += 1
            return status

        def terminate(self, new_status: Status) -> None:
            self.journal.append(f"{self.name}:{new_status.name}")

    return Scripted


_LEAN_LEAF, _STOCK_LEAF = _leaf_class(lean.LeanBehaviour), _leaf_class(py_trees.behaviour.Behaviour)
R, S, F = Status.RUNNING, Status.SUCCESS, Status.FAILURE


def _tree(is_lean: bool, journal: Journal) -> py_trees.behaviour.Behaviour:
    m = lean if is_lean else py_trees.composites
    d = lean if is_lean else py_trees.decorators
    leaf_class = _LEAN_LEAF if is_lean else _STOCK_LEAF

    def leaf(name: str, *script: Status) -> py_trees.behaviour.Behaviour:
        return leaf_class(name, list(script), journal)  # type: ignore[no-any-return]

    # "danger?" fails twice, then succeeds: the running "work" branch is preempted.
    work = m.Sequence("work", memory=True, children=[
        leaf("go?", S),
        m.Parallel("both", policy=ParallelPolicy.SuccessOnAll(synchronise=False), children=[
            leaf("move", R),
            d.Inverter("not stuck", m.Selector("stuck?", memory=False, children=[
                leaf("a", F), leaf("b", R)]))]),
        leaf("after", S)])
    return m.Selector("root", memory=False, children=[
        m.Sequence("flee", memory=False, children=[leaf("danger?", F, F, S), leaf("run", R)]),
        d.Retry("retry", work, num_failures=3)])


def _run(is_lean: bool, edit: Callable[[py_trees.behaviour.Behaviour, Journal], None] | None
         ) -> tuple[Journal, list[list[str]]]:
    """Tick the tree four times (the lean one through its compiled quiet tick)."""
    journal: Journal = []
    root = _tree(is_lean, journal)
    statuses = []
    for tick in range(4):
        if tick == 2 and edit is not None:
            edit(root, journal)
        root.tick_once()
        journal.append("|")
        statuses.append([f"{n.name}={n.status.name}" for n in root.iterate()])
    return journal, statuses


def test_a_preempted_subtree_is_stopped_as_py_trees_stops_it() -> None:
    lean_run, stock_run = _run(True, None), _run(False, None)
    assert lean_run == stock_run
    assert "move:INVALID" in lean_run[0] and "b:INVALID" in lean_run[0]
    assert lean.compile_counts()["bound"] > 0


def test_an_edited_subtree_is_stopped_by_its_own_method() -> None:
    def edit(root: py_trees.behaviour.Behaviour, journal: Journal) -> None:
        stuck = next(n for n in root.iterate() if n.name == "stuck?")
        extra = (_LEAN_LEAF if lean.is_lean(root) else _STOCK_LEAF)("c", [R], journal)
        stuck.add_child(extra)
        extra.status = R  # so that the interrupt must reach it

    lean_run, stock_run = _run(True, edit), _run(False, edit)
    assert lean_run == stock_run
    assert "c:INVALID" in lean_run[0]


def _parallel_run(is_lean: bool, policy: Callable[[list[py_trees.behaviour.Behaviour]],
                                                  ParallelPolicy.Base]) -> list[str]:
    """A parallel whose children finish at different ticks: its verdict and
    the stop of its still RUNNING children, tick by tick."""
    journal: Journal = []
    leaf_class = _LEAN_LEAF if is_lean else _STOCK_LEAF
    kids = [leaf_class("slow", [R, R, R, S], journal), leaf_class("fast", [R, S], journal),
            leaf_class("late fail", [R, R, F, R], journal)]
    m = lean if is_lean else py_trees.composites
    par = m.Parallel("par", policy=policy(kids), children=kids)
    for _ in range(6):
        par.tick_once()
        journal.append(f"{par.status.name} {par.current_child.name if par.current_child else None}"
                       f" {[k.status.name for k in kids]}")
    return journal


def test_a_parallel_concludes_and_stops_as_py_trees_does() -> None:
    for policy in (lambda kids: ParallelPolicy.SuccessOnAll(synchronise=False),
                   lambda kids: ParallelPolicy.SuccessOnAll(synchronise=True),
                   lambda kids: ParallelPolicy.SuccessOnOne(),
                   lambda kids: ParallelPolicy.SuccessOnSelected(kids[1:2])):
        assert _parallel_run(True, policy) == _parallel_run(False, policy)
