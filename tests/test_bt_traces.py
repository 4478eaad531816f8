"""Golden tick-by-tick traces of every composite and decorator kind.

Each case is a small spec with scripted leaves; its trace (statuses, leaf
lifecycle calls, what visitors saw, the tip, feedback messages) is kept in
``tests/data/bt/golden/<case>.txt`` and must come out identical from the
stock build and the lean build, ticked in every mode of ``harness.MODES``.
Regenerate with ``MAPFOCUS_UPDATE_GOLDEN=1`` (from the stock build) and read
the diff: the files are the reference for py_trees' semantics.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import py_trees
import pytest

from mapfocus.bt.build import build_tree
from mapfocus.bt.clock import SimClock
from mapfocus.lang.treespec import Composite, Decorator, Leaf, Node

sys.path.insert(0, str(Path(__file__).parent / "data" / "bt"))
from harness import MODES, render, run
from scripted import Journal, leaf_factory, parse_script

GOLDEN = Path(__file__).parent / "data" / "bt" / "golden"
UPDATE = os.environ.get("MAPFOCUS_UPDATE_GOLDEN") == "1"


def L(name: str) -> Leaf:  # noqa: N802 - reads like the spec it builds
    return Leaf(name, "action", name)


@dataclass(frozen=True)
class Case:
    spec: Node
    scripts: dict[str, str]
    ticks: int
    note: str
    clock_step: float = 0.0  # robot-clock seconds before each tick
    extra: dict[str, str] = field(default_factory=dict)


def seq(name: str, *children: Node, memory: bool) -> Composite:
    return Composite(name, "sequence", children=children, memory=memory)


def sel(name: str, *children: Node, memory: bool) -> Composite:
    return Composite(name, "selector", children=children, memory=memory)


def par(name: str, *children: Node, policy: str, sync: bool = True) -> Composite:
    return Composite(name, "parallel", children=children, policy=policy,  # type: ignore[arg-type]
                     synchronise=sync)


def dec(kind: str, child: Node, param: float | None = None) -> Decorator:
    return Decorator(kind, kind, child, param=param)  # type: ignore[arg-type]


ABC = {"a": "S S S F S S", "b": "R S R S S S", "c": "S F S S S S"}
HI_LO = {"hi": "F F S F F", "lo": "R R R R R"}
MAPPED = "S F R S"

CASES: dict[str, Case] = {
    "sequence_memory_off": Case(
        seq("seq", L("a"), L("b"), L("c"), memory=False), ABC, 6,
        "without memory every tick restarts at a: finished children are stopped "
        "(terminate ->INVALID) first"),
    "sequence_memory_on": Case(
        seq("seq", L("a"), L("b"), L("c"), memory=True), ABC, 6,
        "with memory a RUNNING b is resumed without re-ticking a"),
    "selector_interrupt": Case(
        sel("sel", L("hi"), L("lo"), memory=False), HI_LO, 5,
        "hi SUCCESS at tick 2 preempts RUNNING lo: lo.terminate(RUNNING->INVALID) once"),
    "selector_memory_on": Case(
        sel("sel", L("hi"), L("lo"), memory=True), HI_LO, 5,
        "with memory RUNNING lo is resumed, hi is not re-checked: no interrupt"),
    "selector_stale_lower_priority": Case(
        sel("sel", L("x"), L("y"), memory=False), {"x": "F S S", "y": "S S S"}, 3,
        "py_trees quirk: when the reset choice (first child) is chosen again, lower "
        "priorities are not invalidated, so y keeps its stale SUCCESS"),
    "parallel_all_synchronised": Case(
        par("par", L("a"), L("b"), L("c"), policy="success_on_all"),
        {"a": "R S", "b": "R R R S", "c": "S"}, 5,
        "synchronised: children already SUCCESS are not re-ticked until all succeed"),
    "parallel_all_unsynchronised": Case(
        par("par", L("a"), L("b"), L("c"), policy="success_on_all", sync=False),
        {"a": "R S", "b": "R R R S", "c": "S"}, 5,
        "unsynchronised: every child is ticked every tick"),
    "parallel_one": Case(
        par("par", L("a"), L("b"), policy="success_on_one"), {"a": "R R S", "b": "R"}, 4,
        "success on one: a SUCCESS ends the parallel, RUNNING b is stopped (->INVALID)"),
    "parallel_failure": Case(
        par("par", L("a"), L("b"), policy="success_on_all"), {"a": "R", "b": "R F"}, 3,
        "a FAILURE fails the parallel and stops the RUNNING sibling"),
    "inverter": Case(dec("inverter", L("x")), {"x": MAPPED}, 4, "SUCCESS <-> FAILURE"),
    "retry": Case(dec("retry", L("x"), 3), {"x": "F F S F F F R"}, 7,
                  "FAILURE is RUNNING until the 3rd failure"),
    "repeat": Case(dec("repeat", L("x"), 2), {"x": "S R S S F"}, 5,
                   "SUCCESS is RUNNING until the 2nd success; FAILURE fails"),
    "timeout": Case(dec("timeout", L("x"), 1.0), {"x": "R R R R R S"}, 6,
                    "clock +0.4 s per tick: fails (child ->INVALID) when 1 s has passed",
                    clock_step=0.4),
    "one_shot": Case(dec("one_shot", L("x")), {"x": "F S F"}, 4,
                     "ON_SUCCESSFUL_COMPLETION: FAILURE reruns; after SUCCESS the child "
                     "is never ticked again"),
    **{kind: Case(dec(kind, L("x")), {"x": MAPPED}, 4, kind.replace("_", " "))
       for kind in ("failure_is_success", "failure_is_running", "success_is_failure",
                    "success_is_running", "running_is_failure", "running_is_success")},
    "interrupt_nested": Case(
        sel("root", seq("guarded", L("cond"), L("act"), memory=False),
            seq("work", L("w1"), dec("retry", L("w2"), 2), memory=True), memory=False),
        {"cond": "F F S S F", "act": "R", "w1": "S", "w2": "R"}, 5,
        "a guard passing preempts a RUNNING subtree: w2 (under a retry) is "
        "terminated (RUNNING->INVALID) exactly once"),
    "empty_composites": Case(
        par("par", seq("no steps", memory=False), sel("no options", memory=True),
            policy="success_on_all"), {}, 2,
        "an empty sequence succeeds, an empty selector fails"),
}


def build(case: Case, journal: Journal, *, lean: bool) -> tuple[py_trees.behaviour.Behaviour,
                                                                  SimClock]:
    clock = SimClock()
    scripts = {name: parse_script(text) for name, text in case.scripts.items()}
    root = build_tree(case.spec, make_leaf=leaf_factory(scripts, journal, lean=lean),
                      clock=clock, lean=lean)
    return root, clock


def trace(case: Case, *, lean: bool, mode: str) -> str:
    journal = Journal()
    root, clock = build(case, journal, lean=lean)
    records = run(root, case.ticks, journal, mode, lambda _i: clock.advance(case.clock_step))
    return render(records)


def header(case: Case) -> str:
    root, _ = build(case, Journal(), lean=False)
    tree = py_trees.display.ascii_tree(root)
    scripts = "; ".join(f"{k}={v}" for k, v in case.scripts.items()) or "-"
    lines = [f"# {case.note}", "#", *(f"#   {line}" for line in tree.splitlines()),
             f"# scripts (per update, last repeats): {scripts}"]
    if case.clock_step:
        lines.append(f"# robot clock: +{case.clock_step} s before each tick")
    return "\n".join(lines) + "\n"


def without_visits(text: str) -> str:
    return "".join(line + "\n" for line in text.splitlines() if not line.startswith("  visits"))


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_trace(name: str) -> None:
    case = CASES[name]
    path = GOLDEN / f"{name}.txt"
    golden = header(case) + trace(case, lean=False, mode="visited")
    if UPDATE:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(golden)
    assert path.read_text() == golden, f"stock py_trees no longer matches {path}"
    body = golden[len(header(case)):]
    for mode in MODES:
        stock, lean = (trace(case, lean=x, mode=mode) for x in (False, True))
        assert lean == stock, f"lean differs from stock when ticked by {mode}"
        assert without_visits(stock) == without_visits(body), f"mode {mode}"
        if mode in ("visited", "attached_visited"):
            assert stock == body


def test_interrupted_child_is_terminated_exactly_once() -> None:
    for lean in (False, True):
        journal = Journal()
        root, _ = build(CASES["selector_interrupt"], journal, lean=lean)
        for _ in range(3):
            root.tick_once()
        assert journal.of("lo").count("terminate(RUNNING->INVALID)") == 1
        assert root.children[1].status is py_trees.common.Status.INVALID
        assert journal.of("lo")[-1] == "terminate(RUNNING->INVALID)"


def test_nested_interrupt_reaches_the_leaf_under_a_decorator_once() -> None:
    for lean in (False, True):
        journal = Journal()
        root, _ = build(CASES["interrupt_nested"], journal, lean=lean)
        for _ in range(3):
            root.tick_once()
        assert journal.of("w2").count("terminate(RUNNING->INVALID)") == 1
        assert [n.status.name for n in root.children[1].iterate()] == ["INVALID"] * 4


def test_every_kind_has_a_golden_case() -> None:
    from mapfocus.lang.treespec import COMPOSITES, DECORATORS
    kinds = {n.kind for case in CASES.values() for n in case.spec.walk()
             if not isinstance(n, Leaf)}
    assert set(COMPOSITES) | set(DECORATORS) <= kinds


@pytest.mark.parametrize("name", sorted(CASES))
def test_lean_trees_render_as_stock_ones(name: str) -> None:
    """py_trees.display sees the same tree: kinds, memory, policies, statuses,
    feedback messages, tip, and the visited path a SnapshotVisitor recorded."""
    case = CASES[name]
    renders = []
    for lean in (False, True):
        root, clock = build(case, Journal(), lean=lean)
        tree = py_trees.trees.BehaviourTree(root)
        snapshot = py_trees.visitors.SnapshotVisitor()
        tree.add_visitor(snapshot)
        texts = []
        for _ in range(case.ticks):
            clock.advance(case.clock_step)
            tree.tick()
            texts += [py_trees.display.unicode_tree(root, show_status=True),
                      py_trees.display.ascii_tree(root, show_status=True),
                      py_trees.display.xhtml_tree(root, show_status=True),
                      py_trees.display.unicode_tree(root, visited=snapshot.visited,
                                                    previously_visited=snapshot.previously_visited),
                      py_trees.display.dot_tree(root).to_string()]
        renders.append(texts)
    assert renders[0] == renders[1]
