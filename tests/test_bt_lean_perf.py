"""Compiled quiet ticks are generated once per tree shape, not once per tree."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from mapfocus.bt import lean


class _Leaf(lean.LeanBehaviour):
    def __init__(self, name: str, status: Status) -> None:
        super().__init__(name)
        self.result = status

    def update(self) -> Status:
        return self.result


def _tree(i: int) -> py_trees.trees.BehaviourTree:
    root = lean.Selector(f"root{i}", memory=False, children=[
        lean.Sequence("guarded", memory=False, children=[
            lean.Inverter("not", _Leaf("guard?", Status.SUCCESS)),
            _Leaf("act", Status.RUNNING)]),
        lean.Retry("retry", _Leaf("try", Status.FAILURE), num_failures=3),
        py_trees.behaviours.Running("stock idle")])
    return lean.behaviour_tree(root)


def test_fifty_trees_of_one_shape_compile_once() -> None:
    before = lean.compile_counts()
    trees = [_tree(i) for i in range(50)]
    for tree in trees:
        tree.tick()
        tree.tick()
    after = lean.compile_counts()
    assert after["generated"] - before["generated"] <= 1  # 0 if this shape was seen before
    assert after["bound"] - before["bound"] == 50
    statuses = {tuple(n.status for n in tree.root.iterate()) for tree in trees}
    assert len(statuses) == 1


def test_a_new_shape_is_generated_and_then_shared() -> None:
    def tree(i: int) -> lean.Sequence:
        return lean.Sequence(f"s{i}", memory=True, children=[
            _Leaf("a", Status.SUCCESS), lean.Inverter("i", _Leaf("b", Status.FAILURE)),
            _Leaf("c", Status.SUCCESS), _Leaf("d", Status.RUNNING),
            _Leaf("e", Status.SUCCESS), _Leaf("f", Status.SUCCESS), _Leaf("g", Status.SUCCESS)])

    before = lean.compile_counts()
    roots = [tree(i) for i in range(5)]
    for root in roots:
        root.tick_once()
    after = lean.compile_counts()
    assert after["generated"] - before["generated"] == 1
    assert after["bound"] - before["bound"] == 5
    assert all(r.status is Status.RUNNING and r.current_child is r.children[3] for r in roots)


def test_an_edited_tree_gets_its_own_shape() -> None:
    roots = [lean.Sequence(f"s{i}", memory=False, children=[_Leaf("a", Status.SUCCESS)])
             for i in range(3)]
    for root in roots:
        root.tick_once()
    roots[0].add_child(_Leaf("b", Status.RUNNING))
    for root in roots:
        root.tick_once()
        root.tick_once()
    assert roots[0].status is Status.RUNNING
    assert [r.status for r in roots[1:]] == [Status.SUCCESS] * 2
