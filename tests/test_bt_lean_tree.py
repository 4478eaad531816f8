"""``lean.BehaviourTree``: its short ``tick()`` is py_trees' ``tick()`` to
whoever looks (handlers, visitors, count, statuses), and hands over to
py_trees' own whenever something could tell them apart."""

from __future__ import annotations

from collections.abc import Callable

import py_trees
from py_trees.common import Status

from mapfocus.bt import lean

Journal = list[tuple[str, ...]]


def _root(journal: Journal, *, lean_nodes: bool) -> py_trees.behaviour.Behaviour:
    """A selector over a guarded running branch and a fallback; the guard
    flips every third tick, so the branch is preempted and restarted."""
    ticks = [0]

    class Guard(py_trees.behaviour.Behaviour):
        def update(self) -> Status:
            ticks[0] += 1
            return Status.FAILURE if ticks[0] % 3 == 0 else Status.SUCCESS

    class Work(py_trees.behaviour.Behaviour):
        def initialise(self) -> None:
            journal.append(("initialise", self.name))

        def update(self) -> Status:
            return Status.RUNNING

        def terminate(self, new_status: Status) -> None:
            journal.append(("terminate", self.name, new_status.value))

    kinds = lean if lean_nodes else py_trees.composites
    return kinds.Selector("root", memory=False, children=[
        kinds.Sequence("branch", memory=False, children=[Guard("guard?"), Work("work")]),
        py_trees.behaviours.Running("idle")])


def _run(make: Callable[[py_trees.behaviour.Behaviour], py_trees.trees.BehaviourTree], *,
         lean_nodes: bool, setup: Callable[[py_trees.trees.BehaviourTree, Journal], None],
         ticks: int = 7) -> Journal:
    journal: Journal = []
    tree = make(_root(journal, lean_nodes=lean_nodes))
    setup(tree, journal)
    for i in range(ticks):
        tree.tick(post_tick_handler=(lambda t: journal.append(("one-shot post", str(t.count))))
                  if i % 2 else None)
        journal.append(("statuses", *(f"{n.name}:{n.status.value}" for n in tree.root.iterate())))
    journal.append(("count", str(tree.count)))
    return journal


def _post_handler(tree: py_trees.trees.BehaviourTree, journal: Journal) -> None:
    tree.add_post_tick_handler(lambda t: journal.append(
        ("post", str(t.count), t.root.status.value)))


def _pre_handler(tree: py_trees.trees.BehaviourTree, journal: Journal) -> None:
    _post_handler(tree, journal)
    tree.add_pre_tick_handler(lambda t: journal.append(("pre", str(t.count))))


def _visitor(tree: py_trees.trees.BehaviourTree, journal: Journal) -> None:
    _post_handler(tree, journal)

    class Seen(py_trees.visitors.VisitorBase):
        def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
            journal.append(("visited", behaviour.name, behaviour.status.value))

    tree.add_visitor(Seen(full=False))


def _stock(root: py_trees.behaviour.Behaviour) -> py_trees.trees.BehaviourTree:
    return py_trees.trees.BehaviourTree(root)


def test_the_short_tick_is_py_trees_tick_to_handlers_and_statuses() -> None:
    stock = _run(_stock, lean_nodes=False, setup=_post_handler)
    assert _run(lean.BehaviourTree, lean_nodes=True, setup=_post_handler) == stock
    assert ("terminate", "work", "INVALID") in stock and ("one-shot post", "1") in stock


def test_a_pre_tick_handler_or_a_visitor_gets_py_trees_tick() -> None:
    for setup in (_pre_handler, _visitor):
        stock = _run(_stock, lean_nodes=False, setup=setup)
        assert _run(lean.BehaviourTree, lean_nodes=True, setup=setup) == stock
    assert any(entry[0] == "visited" for entry in _run(_stock, lean_nodes=False,
                                                         setup=_visitor))


def test_a_stock_root_ticks_as_in_py_trees() -> None:
    for setup in (_post_handler, _visitor):
        stock = _run(_stock, lean_nodes=False, setup=setup)
        assert _run(lean.BehaviourTree, lean_nodes=False, setup=setup) == stock


def test_the_short_tick_skips_the_generators() -> None:
    """No tick() generator of the root is made (what the short tick saves)."""
    journal: Journal = []
    root = _root(journal, lean_nodes=True)
    made = []
    original = root.tick

    def counting_tick() -> object:
        made.append(1)
        return original()

    tree = lean.BehaviourTree(root)
    root.tick = counting_tick  # type: ignore[method-assign]
    tree.tick()
    assert made == [] and tree.count == 1 and root.status is Status.RUNNING
    tree.add_visitor(py_trees.visitors.DebugVisitor())
    tree.tick()
    assert made == [1] and tree.count == 2
