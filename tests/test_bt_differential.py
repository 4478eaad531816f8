"""Differential tests: random specs tick identically in every build.

Hypothesis draws trees (depth <= 5, every composite and decorator kind,
empty composites included), leaf scripts (SUCCESS/FAILURE/RUNNING and the
odd INVALID, which py_trees accepts from update()), robot-clock advances and
tick counts. For each, the lean build must match the stock build in every
way of ticking (``harness.MODES``): statuses, each leaf's lifecycle calls in
order, what visitors saw, the tip, feedback messages; and build_tree itself
is checked against an independent translation written here with plain
py_trees constructors.
"""

from __future__ import annotations

import contextlib
import io
import random
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any
from unittest import mock

import py_trees
from hypothesis import example, given
from hypothesis import strategies as st
from py_trees import common, composites, decorators
from py_trees.common import Status

from mapfocus.bt import lean
from mapfocus.bt.build import LEAN_CLASSES, STOCK_CLASSES, build_tree, walk
from mapfocus.bt.clock import SimClock
from mapfocus.lang.treespec import COMPOSITES, DECORATORS, Composite, Decorator, Leaf, Node

sys.path.insert(0, str(Path(__file__).parent / "data" / "bt"))
from harness import MODES, render, run
from scripted import Journal, LeanScriptedLeaf, ScriptedLeaf, leaf_factory

STATUSES = st.sampled_from([Status.SUCCESS, Status.FAILURE, Status.RUNNING])
SCRIPT = st.lists(st.one_of(STATUSES, STATUSES, STATUSES, STATUSES, st.just(Status.INVALID)),
                  min_size=1, max_size=6)


@dataclass
class Shape:
    """A tree without names: ("leaf", script) / (kind, options, children)."""

    kind: str
    options: dict[str, Any]
    children: list[Shape]
    script: list[Status] | None = None


def shapes(depth: int) -> st.SearchStrategy[Shape]:
    leaf = SCRIPT.map(lambda s: Shape("leaf", {}, [], s))
    if depth == 0:
        return leaf
    below = st.deferred(lambda: shapes(depth - 1))
    composite = st.builds(
        lambda kind, memory, policy, sync, children: Shape(
            kind, {"memory": memory, "policy": policy, "synchronise": sync}, children),
        st.sampled_from(COMPOSITES), st.booleans(),
        st.sampled_from(["success_on_all", "success_on_one"]), st.booleans(),
        st.lists(below, min_size=0, max_size=3))
    decorator = st.builds(
        lambda kind, n, seconds, child: Shape(kind, {"n": n, "seconds": seconds}, [child]),
        st.sampled_from(DECORATORS), st.integers(1, 3), st.sampled_from([0.5, 1.0, 2.5]),
        below)
    return st.one_of(leaf, leaf, composite, decorator)


def to_spec(shape: Shape, names: Iterator[int]) -> tuple[Node, dict[str, list[Status]]]:
    """Name every node n0, n1, ... in walk order; return the spec and the scripts."""
    name = f"n{next(names)}"
    if shape.kind == "leaf":
        assert shape.script is not None
        return Leaf(name, "action", name), {name: shape.script}
    scripts: dict[str, list[Status]] = {}
    children = []
    for c in shape.children:
        spec, s = to_spec(c, names)
        children.append(spec)
        scripts.update(s)
    o = shape.options
    if shape.kind in COMPOSITES:
        return Composite(name, shape.kind, tuple(children), memory=o["memory"],  # type: ignore[arg-type]
                         policy=o["policy"], synchronise=o["synchronise"]), scripts
    param = {"retry": o["n"], "repeat": o["n"], "timeout": o["seconds"]}.get(shape.kind)
    return Decorator(name, shape.kind, children[0], param=param), scripts  # type: ignore[arg-type]


@dataclass
class Example:
    spec: Node
    scripts: dict[str, list[Status]]
    steps: list[float]  # robot-clock advance before each tick

    def build(self, journal: Journal, *, lean: bool) -> tuple[py_trees.behaviour.Behaviour,
                                                               SimClock]:
        clock = SimClock()
        root = build_tree(self.spec, make_leaf=leaf_factory(self.scripts, journal, lean=lean),
                          clock=clock, lean=lean)
        return root, clock

    def trace(self, *, lean: bool, mode: str) -> str:
        journal = Journal()
        root, clock = self.build(journal, lean=lean)
        return render(run(root, len(self.steps), journal, mode, self._advance(clock)))

    def _advance(self, clock: SimClock) -> Callable[[int], None]:
        return lambda i: clock.advance(self.steps[i])


@st.composite
def examples(draw: st.DrawFn) -> Example:
    spec, scripts = to_spec(draw(shapes(5)), iter(range(10_000)))
    steps = draw(st.lists(st.sampled_from([0.0, 0.3, 1.0]), min_size=1, max_size=12))
    return Example(spec, scripts, steps)


@given(examples())
def test_lean_and_stock_builds_tick_identically(ex: Example) -> None:
    for mode in MODES:
        assert ex.trace(lean=True, mode=mode) == ex.trace(lean=False, mode=mode), mode


# -- an independent translation, with plain py_trees constructors ---------------

HAND_DECORATORS: dict[str, Callable[..., py_trees.behaviour.Behaviour]] = {
    "inverter": decorators.Inverter, "failure_is_success": decorators.FailureIsSuccess,
    "failure_is_running": decorators.FailureIsRunning,
    "success_is_failure": decorators.SuccessIsFailure,
    "success_is_running": decorators.SuccessIsRunning,
    "running_is_failure": decorators.RunningIsFailure,
    "running_is_success": decorators.RunningIsSuccess,
}


def by_hand(node: Node, scripts: dict[str, list[Status]],
            journal: Journal) -> py_trees.behaviour.Behaviour:
    """The spec as a py_trees user would write it, straight from the docs."""
    if isinstance(node, Leaf):
        return ScriptedLeaf(node.name, scripts[node.name], journal)
    if isinstance(node, Composite):
        kids = [by_hand(c, scripts, journal) for c in node.children]
        if node.kind == "sequence":
            return composites.Sequence(node.name, memory=node.memory, children=kids)
        if node.kind == "selector":
            return composites.Selector(node.name, memory=node.memory, children=kids)
        policy = (common.ParallelPolicy.SuccessOnAll(synchronise=node.synchronise)
                  if node.policy == "success_on_all" else common.ParallelPolicy.SuccessOnOne())
        return composites.Parallel(node.name, policy=policy, children=kids)
    assert isinstance(node, Decorator)
    child = by_hand(node.child, scripts, journal)
    if node.kind == "retry":
        return decorators.Retry(node.name, child, num_failures=node.param)
    if node.kind == "repeat":
        return decorators.Repeat(node.name, child, num_success=node.param)
    if node.kind == "timeout":  # py_trees' own Timeout; its clock is patched below
        return decorators.Timeout(node.name, child, duration=node.param)
    if node.kind == "one_shot":
        return decorators.OneShot(node.name, child,
                                  policy=common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION)
    return HAND_DECORATORS[node.kind](name=node.name, child=child)


@given(examples())
def test_build_tree_matches_a_translation_by_hand(ex: Example) -> None:
    journal = Journal()
    clock = SimClock()
    root = by_hand(ex.spec, ex.scripts, journal)
    with mock.patch.object(decorators, "time", SimpleNamespace(monotonic=clock)):
        by_hand_trace = render(run(root, len(ex.steps), journal, "tick_once",
                                   lambda i: clock.advance(ex.steps[i])))
    assert ex.trace(lean=True, mode="tick_once") == by_hand_trace


@given(examples())
def test_debug_log_is_py_trees_own(ex: Example) -> None:
    """With py_trees logging at DEBUG, lean nodes log exactly what stock ones do."""
    def logged(lean: bool) -> str:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            ex.trace(lean=lean, mode="tick_once")
        return out.getvalue()

    level = py_trees.logging.level
    py_trees.logging.level = py_trees.logging.Level.DEBUG
    try:
        stock_log, lean_log = logged(False), logged(True)
    finally:
        py_trees.logging.level = level
    # the leaves' own classes differ by name; all py_trees classes log the stock names
    assert lean_log.replace("LeanScriptedLeaf", "ScriptedLeaf") == stock_log


def test_debug_log_is_not_empty() -> None:
    """The comparison above compares something: py_trees does log at DEBUG."""
    out = io.StringIO()
    level = py_trees.logging.level
    py_trees.logging.level = py_trees.logging.Level.DEBUG
    try:
        with contextlib.redirect_stdout(out):
            lean.Sequence("s", memory=False, children=[]).tick_once()
    finally:
        py_trees.logging.level = level
    assert "Sequence.tick()" in out.getvalue()


# -- mixed trees: lean and stock nodes under each other ------------------------------


Classes = dict[str, Callable[..., py_trees.behaviour.Behaviour]]


def mixed(node: Node, scripts: dict[str, list[Status]], journal: Journal, pick: Callable[[], bool],
          clock: SimClock, classes: Callable[[bool], Classes]) -> py_trees.behaviour.Behaviour:
    """The spec with each node, leaves included, lean if ``pick()`` says so."""
    is_lean = pick()
    if isinstance(node, Leaf):
        leaf_class = LeanScriptedLeaf if is_lean else ScriptedLeaf
        return leaf_class(node.name, scripts[node.name], journal)
    kinds = classes(is_lean)
    if isinstance(node, Composite):
        kids = [mixed(c, scripts, journal, pick, clock, classes) for c in node.children]
        if node.kind == "parallel":
            policy = (common.ParallelPolicy.SuccessOnAll(synchronise=node.synchronise)
                      if node.policy == "success_on_all" else common.ParallelPolicy.SuccessOnOne())
            return kinds["parallel"](node.name, policy=policy, children=kids)
        return kinds[node.kind](node.name, memory=node.memory, children=kids)
    assert isinstance(node, Decorator)
    child = mixed(node.child, scripts, journal, pick, clock, classes)
    extra: dict[str, Any] = {
        "retry": {"num_failures": node.param}, "repeat": {"num_success": node.param},
        "timeout": {"duration": node.param, "clock": clock},
        "one_shot": {"policy": common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION},
    }.get(node.kind, {})
    return kinds[node.kind](node.name, child, **extra)


def plain_classes(is_lean: bool) -> Classes:
    return dict(LEAN_CLASSES if is_lean else STOCK_CLASSES)


@given(examples(), st.integers(0, 2**32 - 1))
def test_any_mix_of_lean_and_stock_nodes_ticks_as_stock(ex: Example, seed: int) -> None:
    for mode in MODES:
        journal, clock, rng = Journal(), SimClock(), random.Random(seed)
        root = mixed(ex.spec, ex.scripts, journal, lambda r=rng: r.random() < 0.5, clock,
                     plain_classes)
        got = render(run(root, len(ex.steps), journal, mode,
                         lambda i, c=clock: c.advance(ex.steps[i])))
        assert got == ex.trace(lean=False, mode=mode), mode


def hooked(classes: Classes, journal: Journal) -> Classes:
    """Subclasses of each class whose initialise()/terminate() are journaled
    (and still do their class's work: Retry resets, OneShot latches...)."""
    def subclass(base: Any) -> Any:
        def initialise(self: Any) -> None:
            journal.record(self.name, "initialise()")
            base.initialise(self)

        def terminate(self: Any, new_status: Status) -> None:
            journal.record(self.name, f"terminate({self.status.name}->{new_status.name})")
            base.terminate(self, new_status)

        return type(f"Hooked{base.__name__}", (base,),
                    {"initialise": initialise, "terminate": terminate})

    return {kind: subclass(cls) for kind, cls in classes.items()}


@given(examples())
def test_hooks_of_composites_and_decorators_are_called_as_in_py_trees(ex: Example) -> None:
    """A composite or decorator with its own hooks is compiled with calls to them."""
    def trace(is_lean: bool, mode: str) -> str:
        journal, clock = Journal(), SimClock()
        classes = hooked(dict(LEAN_CLASSES if is_lean else STOCK_CLASSES), journal)
        root = mixed(ex.spec, ex.scripts, journal, lambda: is_lean, clock, lambda _: classes)
        return render(run(root, len(ex.steps), journal, mode,
                          lambda i: clock.advance(ex.steps[i])))

    for mode in ("tick_once", "attached", "visited"):
        assert trace(True, mode) == trace(False, mode), mode


def test_success_on_selected_parallels_tick_as_stock() -> None:
    def trace(is_lean: bool) -> str:
        journal = Journal()
        leaf = LeanScriptedLeaf if is_lean else ScriptedLeaf
        kids = [leaf("a", [Status.RUNNING, Status.SUCCESS], journal),
                leaf("b", [Status.RUNNING] * 3 + [Status.SUCCESS], journal),
                leaf("c", [Status.RUNNING], journal)]
        policy = common.ParallelPolicy.SuccessOnSelected([kids[0], kids[1]], synchronise=True)
        cls = lean.Parallel if is_lean else composites.Parallel
        root = cls("par", policy=policy, children=kids)
        return render(run(root, 6, journal, "tick_once"))

    assert trace(True) == trace(False)


class Stutter(py_trees.behaviour.Behaviour):
    """A stock behaviour whose tick() yields itself twice: first RUNNING, then
    its final status. py_trees' composites react to the first yield already."""

    def __init__(self, name: str, final: Status) -> None:
        super().__init__(name)
        self.final = final

    def update(self) -> Status:
        return self.final

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        self.status = Status.RUNNING
        yield self
        yield from super().tick()


def test_foreign_children_are_checked_after_every_yield() -> None:
    def trace(is_lean: bool, mode: str) -> str:
        journal = Journal()
        kinds = LEAN_CLASSES if is_lean else STOCK_CLASSES
        leaf = LeanScriptedLeaf if is_lean else ScriptedLeaf
        root = kinds["selector"]("sel", memory=False, children=[
            kinds["sequence"]("seq", memory=False, children=[
                Stutter("stutter", Status.SUCCESS), leaf("after", [Status.SUCCESS], journal)]),
            leaf("fallback", [Status.RUNNING], journal)])
        return render(run(root, 3, journal, mode))

    for mode in MODES:
        assert trace(True, mode) == trace(False, mode), mode
# -- trees edited between ticks --------------------------------------------------------

EDITS = ("remove", "add", "insert", "prepend", "replace", "remove_all", "new_list",
         "list_append", "redecorate")


def edit(root: py_trees.behaviour.Behaviour, pick: int, how: str, journal: Journal,
         script: list[Status], *, lean: bool) -> None:
    """Edit the tree as py_trees users do (its API, or the children list itself)."""
    nodes = [n for n in walk(root) if n.children]
    if not nodes:
        return
    node = nodes[pick % len(nodes)]
    leaf = (LeanScriptedLeaf if lean else ScriptedLeaf)("new", script, journal)
    if isinstance(node, decorators.Decorator):
        if how == "redecorate":  # swap the decorated child in place
            if node.decorated.status is Status.RUNNING:
                node.decorated.stop(Status.INVALID)
            node.children[0] = node.decorated = leaf
            leaf.parent = node
        return
    victim = node.children[pick % len(node.children)] if node.children else None
    if how == "remove" and victim is not None:
        node.remove_child(victim)
    elif how == "add":
        node.add_child(leaf)
    elif how == "insert":
        node.insert_child(leaf, pick % (len(node.children) + 1))
    elif how == "prepend":
        node.prepend_child(leaf)
    elif how == "replace" and victim is not None:
        node.replace_child(victim, leaf)
    elif how == "remove_all":
        node.remove_all_children()
    elif how == "new_list":
        node.children = [*node.children, leaf]
        leaf.parent = node
    elif how == "list_append":
        node.children.append(leaf)
        leaf.parent = node


# Found by hypothesis: removing the running child of a memory selector makes
# py_trees' own Selector assert on the next tick; both builds must do so.
@example(Example(Composite("n0", "selector", memory=True, children=(
    Leaf("n1", "action", "n1"), Leaf("n2", "action", "n2"))),
    {"n1": [Status.RUNNING], "n2": [Status.SUCCESS]}, [0.0, 0.0]),
    0, "remove", [Status.INVALID], 1)
@given(examples(), st.integers(0, 1000), st.sampled_from(EDITS), SCRIPT, st.integers(0, 12))
def test_edited_trees_tick_as_stock(ex: Example, pick: int, how: str, script: list[Status],
                                    when: int) -> None:
    """Compiled quiet ticks notice the edit and stay exact."""
    for mode in ("tick_once", "attached", "visited"):
        traces = []
        for is_lean in (True, False):
            journal = Journal()
            root, clock = ex.build(journal, lean=is_lean)
            at = min(when, len(ex.steps))

            def before(i: int, root: py_trees.behaviour.Behaviour = root, clock: SimClock = clock,
                       journal: Journal = journal, is_lean: bool = is_lean, at: int = at) -> None:
                if i == at:
                    edit(root, pick, how, journal, script, lean=is_lean)
                clock.advance(ex.steps[i])

            traces.append(render(run(root, len(ex.steps), journal, mode, before)))
        assert traces[0] == traces[1], mode


def test_compiled_plan_is_rebuilt_after_an_edit() -> None:
    journal = Journal()
    seq = lean.Sequence("seq", memory=False, children=[
        LeanScriptedLeaf("a", [Status.SUCCESS], journal)])
    seq.tick_once()
    plan = seq._plan
    assert plan is not None and plan.valid
    seq.add_child(LeanScriptedLeaf("b", [Status.RUNNING], journal))
    seq.tick_once()  # the old code notices the new child and hands over
    assert not plan.valid and seq.status is Status.RUNNING
    assert journal.of("b") == ["initialise()", "update()=RUNNING"]
    seq.tick_once()
    assert seq._plan is not plan and seq._plan is not None and seq._plan.valid
