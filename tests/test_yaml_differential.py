"""Differential test: a behaviour document in YAML ticks as the same tree built by hand.

Hypothesis writes random behaviour files (``version: 1``, ``kind: behaviours``):
LLBs bound to one scripted test primitive (``scripted``, whose ``script`` such
as ``"RRSF"`` gives its status per update, cycling), and HLBs whose trees nest
every composite (``sequence``, ``selector``, ``fallback``, ``parallel``; memory
true and false; both parallel policies, ``synchronise`` given or not), every
decorator kind with valid parameters, ``condition:`` leaves, inline
``action:`` leaves, and references to LLBs and to earlier HLBs (so never a
cycle), bare or with arguments, literal or passed on as ``$param``.

Each file goes the real way: :func:`mapfocus.lang.rules.check_rules` (no
diagnostics), :class:`mapfocus.lang.behaviourfiles.Expander` with the test's own
:class:`~mapfocus.lang.manifests.ActionRegistry`, then
:func:`mapfocus.bt.build.build_tree` with ``lean=True`` and ``lean=False``.
Independently, the same tree is built by hand from the generated Python data
(never from the spec): plain ``py_trees.composites`` and ``py_trees.decorators``
constructors, with py_trees' own ``Timeout`` reading a fake clock through a
patched ``time.monotonic``. The three trees are ticked on fake clocks advanced
identically before each tick; per tick, the status of every node (by its
position in the tree walk) and every leaf's ``initialise()``, ``update()`` and
``terminate()`` calls, in call order, must agree.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any, Literal, TypeAlias, cast
from unittest import mock

import numpy as np
import py_trees
import pytest
import yaml
from hypothesis import event, given, settings
from hypothesis import strategies as st
from py_trees import common, composites, decorators
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from mapfocus.bt import lean as bt_lean
from mapfocus.bt.build import build_tree, walk
from mapfocus.bt.clock import SimClock
from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.focus.metrics import Param
from mapfocus.lang import treespec as spec
from mapfocus.lang.behaviourfiles import Expander
from mapfocus.lang.conditions import Condition, ConditionView, MapView, compile_condition
from mapfocus.lang.manifests import ActionRegistry
from mapfocus.lang.plugins import Plugins
from mapfocus.lang.rules import RuleSet, check_rules
from mapfocus.model.robotstate import RobotState
from mapfocus.robot.actions import Action, RobotContext, build_action

# -- leaves: the scripted primitive (YAML side) and its by-hand twin ------------------

LETTERS = {"S": Status.SUCCESS, "F": Status.FAILURE, "R": Status.RUNNING}
Journal: TypeAlias = list[str]


class _Recorded:
    """Mixed into every leaf: records its lifecycle calls as ``"POS.call"``.

    ``pos`` is the leaf's position in the tree walk, set once the tree is
    built, so leaves of the three trees are matched by place, not by name.
    """

    name: str
    status: Status
    journal: Journal
    pos: int = -1

    def record(self, call: str) -> None:
        self.journal.append(f"{self.pos}.{call}")

    def initialise(self) -> None:
        self.record("initialise()")

    def terminate(self, new_status: Status) -> None:
        self.record(f"terminate({self.status.name}->{new_status.name})")


class _Script(_Recorded):
    """Plays ``script`` (letters S/F/R), one letter per update(), cycling; the
    count runs across restarts, so a leaf's statuses differ between runs."""

    script: str
    updates: int = 0

    def update(self) -> Status:
        status = LETTERS[self.script[self.updates % len(self.script)]]
        self.updates += 1
        self.record(f"update()={status.name}")
        return status


class ScriptedAction(_Script, Action):
    """The test primitive ``scripted``: an Action like any registered one, built
    by ``build_action``; it finds its journal in the robot context."""

    primitive = "scripted"
    params = {"script": Param("str", doc="statuses per update, cycling: S, F or R")}

    def configure(self, *, script: str) -> None:
        if not script or set(script) - set(LETTERS):
            raise ValueError(f"bad script {script!r}")
        self.script = script
        self.journal = self.ctx.extras["journal"]


ACTIONS = ActionRegistry()
ACTIONS.register(ScriptedAction)
PLUGINS = Plugins(actions=ACTIONS)


class CompiledCondition(_Recorded, Behaviour):
    """A ``condition:`` leaf as the compiler makes one (SUCCESS while the
    compiled expression holds, FAILURE otherwise), with its calls recorded."""

    def __init__(self, name: str, condition: Condition, view: ConditionView,
                 journal: Journal) -> None:
        super().__init__(name)
        self.condition, self.view, self.journal = condition, view, journal

    def update(self) -> Status:
        status = Status.SUCCESS if self.condition.test(self.view) else Status.FAILURE
        self.record(f"update()={status.name}")
        return status


class HandScripted(_Script, Behaviour):
    """The by-hand leaf: a plain py_trees behaviour playing the script."""

    def __init__(self, name: str, script: str, journal: Journal) -> None:
        super().__init__(name)
        self.script, self.journal = script, journal


class HandConstant(_Recorded, Behaviour):
    """The by-hand condition: its value, worked out from the generated data."""

    def __init__(self, name: str, value: bool, journal: Journal) -> None:
        super().__init__(name)
        self.value, self.journal = value, journal

    def update(self) -> Status:
        status = Status.SUCCESS if self.value else Status.FAILURE
        self.record(f"update()={status.name}")
        return status


# -- the generated data: a behaviour document as Python values --------------------------


@dataclass(frozen=True)
class Arg:
    """``$name``: the value of the enclosing behaviour's parameter ``name``."""

    name: str


Value: TypeAlias = str | bool | Arg


@dataclass(frozen=True)
class Call:
    """A reference to an LLB or HLB. Without arguments it is written bare
    (``L0``), as an empty mapping (``{L0: {}}``) or with null (``{L0: null}``)."""

    target: str
    args: tuple[tuple[str, Value], ...] = ()
    form: Literal["bare", "empty", "null"] = "bare"


@dataclass(frozen=True)
class Cond:
    expr: str  # true, false, $flag or not $flag


@dataclass(frozen=True)
class Inline:
    """``{action: scripted, with: {script: ...}, name: ...}``."""

    script: Value
    label: str | None = None


@dataclass(frozen=True)
class Comp:
    key: str  # sequence, selector, fallback or parallel, as written
    children: tuple[Tree, ...]
    memory: bool = False  # sequence / selector / fallback
    policy: str | None = None  # parallel; None: not written (success_on_all)
    synchronise: bool | None = None  # parallel; None: not written (true)
    label: str | None = None  # the optional ``name:``


@dataclass(frozen=True)
class Deco:
    kind: str  # one of spec.DECORATORS
    child: Tree
    param: int | float | None = None  # attempts / times / seconds, as written


Tree: TypeAlias = Call | Cond | Inline | Comp | Deco


@dataclass(frozen=True)
class Decl:
    """A declared parameter: ``{kind: K, default: D}``, ``{kind: K}``, or the
    short form ``K`` (required)."""

    kind: Literal["str", "bool"]
    default: str | bool | None = None  # None: required
    short: bool = False


@dataclass(frozen=True)
class Llb:
    """``action: scripted`` with ``script`` literal, or ``$s`` when ``decl``
    declares the parameter ``s``."""

    script: str | None
    decl: Decl | None = None


@dataclass(frozen=True)
class Hlb:
    tree: Tree
    params: dict[str, Decl] = field(default_factory=dict)  # "p" (str), "flag" (bool)


@dataclass(frozen=True)
class Doc:
    llbs: dict[str, Llb]
    hlbs: dict[str, Hlb]  # file order; an HLB refers only to earlier ones; the last is run
    top_args: dict[str, str | bool] = field(default_factory=dict)

    @property
    def top(self) -> str:
        return list(self.hlbs)[-1]


COMPOSITE_KEYS = ("sequence", "selector", "fallback", "parallel")
CANONICAL = {"sequence": "sequence", "selector": "selector", "fallback": "selector",
             "parallel": "parallel"}


# -- writing the document as YAML ----------------------------------------------------------


def _value(v: Value) -> Any:
    return f"${v.name}" if isinstance(v, Arg) else v


def _decl(d: Decl) -> Any:
    if d.short:
        return d.kind
    return {"kind": d.kind} if d.default is None else {"kind": d.kind, "default": d.default}


def _tree(node: Tree) -> Any:
    if isinstance(node, Call):
        if node.args:
            return {node.target: {k: _value(v) for k, v in node.args}}
        return {"bare": node.target, "empty": {node.target: {}},
                "null": {node.target: None}}[node.form]
    if isinstance(node, Cond):
        return {"condition": node.expr}
    if isinstance(node, Inline):
        out: dict[str, Any] = {"action": "scripted", "with": {"script": _value(node.script)}}
        if node.label is not None:
            out["name"] = node.label
        return out
    if isinstance(node, Comp):
        body: dict[str, Any] = {}
        if node.label is not None:
            body["name"] = node.label
        if node.key == "parallel":
            if node.policy is not None:
                body["policy"] = node.policy
            if node.synchronise is not None:
                body["synchronise"] = node.synchronise
        else:
            body["memory"] = node.memory
        body["children"] = [_tree(c) for c in node.children]
        return {node.key: body}
    pname = spec.DECORATOR_PARAMS.get(node.kind)
    if pname is None:
        return {node.kind: _tree(node.child)}
    return {node.kind: {pname: node.param, "child": _tree(node.child)}}


def to_yaml(doc: Doc) -> str:
    """The document as a file; safe_dump quotes strings YAML would read otherwise
    (the condition ``true``), and writes booleans as ``true``/``false``."""
    llb: dict[str, Any] = {}
    for name, d in doc.llbs.items():
        body: dict[str, Any] = {}
        if d.decl is not None:
            body["params"] = {"s": _decl(d.decl)}
        body["action"] = "scripted"
        body["with"] = {"script": "$s" if d.script is None else d.script}
        llb[name] = body
    hlb: dict[str, Any] = {}
    for name, h in doc.hlbs.items():
        hbody: dict[str, Any] = {}
        if h.params:
            hbody["params"] = {k: _decl(d) for k, d in h.params.items()}
        hbody["tree"] = _tree(h.tree)
        hlb[name] = hbody
    data = {"version": 1, "kind": "behaviours", "llb": llb, "hlb": hlb}
    return yaml.safe_dump(data, sort_keys=False, width=100)


# -- the strategy ------------------------------------------------------------------------

# Short mixed scripts, and long RUNNING stretches so that timeouts get to fire.
SCRIPTS = st.one_of(
    st.text(alphabet="SFR", min_size=1, max_size=4),
    st.builds(lambda n, end: "R" * n + end, st.integers(2, 8), st.sampled_from(["S", "F", ""])),
)
COUNTS = st.sampled_from([1, 2, 3, 2.0])  # 2.0: a whole float is a valid count too
SECONDS = st.sampled_from([0.5, 1, 1.5, 2, 3])  # clock steps are 0, 0.5 or 1 per tick
MAX_NODES = 30  # per HLB, references expanded: keeps examples fast


def _decls(kind: Literal["str", "bool"]) -> st.SearchStrategy[Decl]:
    """Half with a default (an argument may then be left out), half required."""
    default: st.SearchStrategy[str | bool] = SCRIPTS if kind == "str" else st.booleans()
    with_default = st.builds(Decl, st.just(kind), default)
    return st.one_of(with_default, with_default, st.just(Decl(kind)),
                     st.just(Decl(kind, short=True)))


@dataclass
class _Drawing:
    """What a tree being drawn may use: the LLBs, the earlier HLBs with their
    expanded sizes, the parameters of the HLB it belongs to, a node budget."""

    llbs: dict[str, Llb]
    hlbs: dict[str, Hlb]
    sizes: dict[str, int]
    params: dict[str, Decl]
    budget: int
    labels: Iterator[int]


def _arg_value(draw: st.DrawFn, kind: str, d: _Drawing) -> Value:
    """A literal of ``kind``, or mostly ``$p``/``$flag`` when the HLB has that
    parameter (so that the arguments given to an HLB matter)."""
    own = "p" if kind == "str" else "flag"
    if own in d.params and d.params[own].kind == kind and draw(st.integers(0, 3)) > 0:
        return Arg(own)
    return draw(SCRIPTS) if kind == "str" else draw(st.booleans())


def _call(draw: st.DrawFn, target: str, params: dict[str, Decl], d: _Drawing) -> Call:
    """Required parameters always get an argument, optional ones sometimes."""
    args = tuple((k, _arg_value(draw, decl.kind, d)) for k, decl in params.items()
                 if decl.default is None or draw(st.booleans()))
    form = "bare" if args else draw(st.sampled_from(["bare", "empty", "null"]))
    event(f"reference to an {'LLB' if target in d.llbs else 'HLB'}"
          + (" with arguments" if args else f", {form}"))
    if any(isinstance(v, Arg) for _, v in args):
        event("argument passed on as $param")
    return Call(target, args, form)


def _leaf(draw: st.DrawFn, d: _Drawing) -> Tree:
    hlbs = [h for h, size in d.sizes.items() if size <= max(d.budget, 1)]
    what = draw(st.sampled_from(["llb", "llb", "cond", "inline"] + ["hlb"] * 2 * bool(hlbs)))
    if what == "llb":
        name = draw(st.sampled_from(sorted(d.llbs)))
        llb = d.llbs[name]
        d.budget -= 1
        return _call(draw, name, {"s": llb.decl} if llb.decl else {}, d)
    if what == "hlb":
        name = draw(st.sampled_from(hlbs))
        d.budget -= d.sizes[name]
        return _call(draw, name, d.hlbs[name].params, d)
    d.budget -= 1
    if what == "cond":
        if "flag" in d.params and draw(st.integers(0, 3)) > 0:
            return Cond(draw(st.sampled_from(["$flag", "not $flag"])))
        return Cond(draw(st.sampled_from(["true", "false"])))
    label = draw(st.sampled_from([None, f"a{next(d.labels)}"]))
    return Inline(_arg_value(draw, "str", d), label)


def _node(draw: st.DrawFn, d: _Drawing, depth: int, *, branch: bool = False) -> Tree:
    """A tree of at most ``depth`` levels below this node; a leaf one time in
    three, unless ``branch`` (the root of the HLB that is run)."""
    if depth == 0 or d.budget < 2 or (not branch and draw(st.integers(0, 2)) == 0):
        return _leaf(draw, d)
    d.budget -= 1
    if draw(st.booleans()):
        # timeout thrice as often: the only decorator reading the clock
        kind = draw(st.sampled_from((*spec.DECORATORS, "timeout", "timeout")))
        event(f"decorator {kind}")
        param: int | float | None = {"retry": draw(COUNTS), "repeat": draw(COUNTS),
                                     "timeout": draw(SECONDS)}.get(kind)
        return Deco(kind, _node(draw, d, depth - 1), param)
    key = draw(st.sampled_from(COMPOSITE_KEYS))
    memory = draw(st.booleans())
    policy = draw(st.sampled_from([None, "success_on_all", "success_on_one"]))
    sync = draw(st.sampled_from([None, True, False]))
    event(f"composite {key}" + (f" {policy}" if key == "parallel" else f" memory={memory}"))
    label = draw(st.sampled_from([None, f"c{next(d.labels)}"]))
    children = tuple(_node(draw, d, depth - 1) for _ in range(draw(st.integers(1, 3))))
    if key != "parallel":
        policy = sync = None
    return Comp(key, children, memory, policy, sync, label)


def size(node: Tree, doc_hlbs: dict[str, Hlb], llbs: dict[str, Llb]) -> int:
    """Nodes of the expanded tree (an HLB reference is its whole tree)."""
    if isinstance(node, Call):
        return 1 if node.target in llbs else size(doc_hlbs[node.target].tree, doc_hlbs, llbs)
    if isinstance(node, Comp):
        return 1 + sum(size(c, doc_hlbs, llbs) for c in node.children)
    if isinstance(node, Deco):
        return 1 + size(node.child, doc_hlbs, llbs)
    return 1


@st.composite
def documents(draw: st.DrawFn) -> Doc:
    llbs: dict[str, Llb] = {}
    for i in range(draw(st.integers(1, 3))):
        if draw(st.integers(0, 2)) == 0:
            llbs[f"L{i}"] = Llb(draw(SCRIPTS))
        else:
            llbs[f"L{i}"] = Llb(None, draw(_decls("str")))
    hlbs: dict[str, Hlb] = {}
    sizes: dict[str, int] = {}
    labels = iter(range(10_000))
    n_hlbs = draw(st.integers(1, 4))
    for j in range(n_hlbs):
        params: dict[str, Decl] = {}
        if draw(st.booleans()):
            params["p"] = draw(_decls("str"))
        if draw(st.booleans()):
            params["flag"] = draw(_decls("bool"))
        drawing = _Drawing(llbs, hlbs, sizes, params, MAX_NODES, labels)
        tree = _node(draw, drawing, 4, branch=j == n_hlbs - 1)
        name = f"H{j}"
        hlbs[name] = Hlb(tree, params)
        sizes[name] = size(tree, hlbs, llbs)
    top = hlbs[list(hlbs)[-1]]
    nodes = sizes[list(hlbs)[-1]]
    event(f"nodes in the tree run: {'1' if nodes == 1 else '2-9' if nodes < 10 else '10+'}")
    top_args: dict[str, str | bool] = {}
    for k, decl in top.params.items():
        if decl.default is None:  # expand() is given what the file leaves open
            top_args[k] = draw(SCRIPTS) if decl.kind == "str" else draw(st.booleans())
    return Doc(llbs, hlbs, top_args)


# The clock advance before each tick, for N ticks, N from 1 to 30 (drawn first:
# a plain list strategy keeps most lists short, and timeouts need long runs).
STEPS = st.integers(1, 30).flatmap(
    lambda n: st.lists(st.sampled_from([0.0, 0.5, 1.0]), min_size=n, max_size=n))


# -- the YAML way: check_rules -> Expander -> build_tree ------------------------------------


def check(text: str) -> RuleSet:
    """check_rules on ``text`` with the test's own action registry, asserting
    it finds nothing wrong."""
    sink = Diagnostics()
    rules = check_rules("generated.yaml", sink, text=text, plugins=PLUGINS)
    assert [d.format() for d in sink.items] == []
    assert rules is not None
    return rules


def expand(rules: RuleSet, doc: Doc) -> spec.Node:
    sink = Diagnostics()
    root = Expander(rules.behaviours, sink, actions=ACTIONS).expand(doc.top, doc.top_args)
    assert [d.format() for d in sink.items] == []
    assert root is not None
    return root


def yaml_tree(rules: RuleSet, root: spec.Node, journal: Journal, clock: SimClock, *,
              lean: bool) -> Behaviour:
    """build_tree with a make_leaf like the compiler's: actions from the
    registry, conditions compiled against the file's types, read on a view
    holding the leaf's parameters."""
    ctx = RobotContext("r1", adapter=cast(Any, None), focused_map=cast(Any, None),
                       rng=np.random.default_rng(0), extras={"journal": journal})
    view_state = RobotState("r1")

    def make_leaf(leaf: spec.Leaf) -> Behaviour:
        if leaf.kind == "action":
            return build_action(ACTIONS, leaf.key, leaf.name, ctx, leaf.params)
        sink = Diagnostics()
        kinds = {k: "bool" if isinstance(v, bool) else "str" for k, v in leaf.params.items()}
        condition = compile_condition(leaf.key, origin=leaf.mark or Mark("<test>"),
                                      types=rules.types, params=kinds, diagnostics=sink)
        assert condition is not None, [d.format() for d in sink.items]
        return CompiledCondition(leaf.name, condition,
                                 MapView([], view_state, params=leaf.params), journal)

    return build_tree(root, make_leaf=make_leaf, clock=clock, lean=lean)


# -- the hand way: plain py_trees constructors, from the generated data ----------------------

HAND_DECORATORS: dict[str, Callable[..., Behaviour]] = {
    "inverter": decorators.Inverter,
    "failure_is_success": decorators.FailureIsSuccess,
    "failure_is_running": decorators.FailureIsRunning,
    "success_is_failure": decorators.SuccessIsFailure,
    "success_is_running": decorators.SuccessIsRunning,
    "running_is_failure": decorators.RunningIsFailure,
    "running_is_success": decorators.RunningIsSuccess,
}


def _resolve(v: Value, env: dict[str, str | bool]) -> str | bool:
    return env[v.name] if isinstance(v, Arg) else v


def by_hand(doc: Doc, node: Tree, env: dict[str, str | bool], journal: Journal,
            name: str | None = None) -> Behaviour:
    """``node`` as a py_trees user would write it, arguments bound from ``env``.

    ``name``: an HLB's tree takes the HLB's name (the outermost one when an
    HLB's tree is itself a reference); everything else is named as the
    behaviour file format says (a leaf after its LLB or expression, an inline
    action after ``name:`` or its primitive, a composite after ``name:`` or its
    kind, ``fallback`` being ``selector``, a decorator after its kind).
    """
    if isinstance(node, Call):
        args = {k: _resolve(v, env) for k, v in node.args}
        llb = doc.llbs.get(node.target)
        if llb is not None:
            if llb.script is not None:
                script = llb.script
            else:
                assert llb.decl is not None
                script = str(args.get("s", llb.decl.default))
            return HandScripted(name or node.target, script, journal)
        hlb = doc.hlbs[node.target]
        inner: dict[str, str | bool] = {k: d.default for k, d in hlb.params.items()
                                        if d.default is not None}
        inner.update(args)
        return by_hand(doc, hlb.tree, inner, journal, name or node.target)
    if isinstance(node, Cond):
        if node.expr in ("true", "false"):
            value = node.expr == "true"
        else:
            value = bool(env["flag"]) if node.expr == "$flag" else not env["flag"]
        return HandConstant(name or node.expr, value, journal)
    if isinstance(node, Inline):
        return HandScripted(name or node.label or "scripted", str(_resolve(node.script, env)),
                            journal)
    if isinstance(node, Comp):
        label = name or node.label or CANONICAL[node.key]
        kids = [by_hand(doc, c, env, journal) for c in node.children]
        if node.key == "sequence":
            return composites.Sequence(label, memory=node.memory, children=kids)
        if node.key in ("selector", "fallback"):
            return composites.Selector(label, memory=node.memory, children=kids)
        policy: common.ParallelPolicy.Base = (
            common.ParallelPolicy.SuccessOnOne() if node.policy == "success_on_one"
            else common.ParallelPolicy.SuccessOnAll(
                synchronise=True if node.synchronise is None else node.synchronise))
        return composites.Parallel(label, policy=policy, children=kids)
    label = name or node.kind
    child = by_hand(doc, node.child, env, journal)
    if node.kind == "retry":
        return decorators.Retry(label, child, num_failures=int(node.param or 0))
    if node.kind == "repeat":
        return decorators.Repeat(label, child, num_success=int(node.param or 0))
    if node.kind == "timeout":  # py_trees' own Timeout: run_all patches its time.monotonic
        return decorators.Timeout(label, child, duration=float(node.param or 0))
    if node.kind == "one_shot":
        return decorators.OneShot(label, child,
                                  policy=common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION)
    return HAND_DECORATORS[node.kind](name=label, child=child)


# -- ticking and recording ------------------------------------------------------------------


def outline(root: Behaviour) -> list[str]:
    """Each node's depth, py_trees class and name, in walk order: the trees must
    have the same shape for positions to mean the same node.

    The class is the node's first py_trees class (lean classes and
    ClockTimeout subclass py_trees' ``Sequence``, ..., ``Timeout``), or
    ``leaf`` for the test's leaves.
    """
    def family(n: Behaviour) -> str:
        if isinstance(n, _Recorded):
            return "leaf"
        return next(c.__name__ for c in type(n).__mro__ if c.__module__.startswith("py_trees."))

    out = []

    def visit(n: Behaviour, depth: int) -> None:
        out.append(f"{'  ' * depth}{family(n)} {n.name}")
        for c in n.children:
            visit(c, depth + 1)

    visit(root, 0)
    return out


def number_leaves(root: Behaviour) -> None:
    for pos, node in enumerate(walk(root)):
        if isinstance(node, _Recorded):
            node.pos = pos


def ticked(root: Behaviour, tick: Callable[[], object], steps: list[float],
           clock: SimClock, journal: Journal) -> list[str]:
    """Per tick: every node's status (S/F/R/I, walk order) and the leaf calls made."""
    number_leaves(root)
    lines = []
    for i, step in enumerate(steps):
        clock.advance(step)
        start = len(journal)
        tick()
        statuses = "".join(n.status.name[0] for n in walk(root))
        lines.append(f"t{i} {statuses} | {' '.join(journal[start:])}")
    return lines


@dataclass
class Runs:
    outlines: dict[str, list[str]]
    traces: dict[str, list[str]]


def run_all(doc: Doc, steps: list[float], text: str | None = None, *,
            through_tree: bool = True) -> Runs:
    """Check, expand, build and tick the YAML trees (lean, stock) and the hand one.

    ``through_tree``: tick the YAML trees as compile_robot does, through a
    BehaviourTree (lean-attached for the lean tree), else by ``tick_once()``;
    the hand tree is always ticked by ``tick_once()``.
    """
    rules = check(to_yaml(doc) if text is None else text)
    root_spec = expand(rules, doc)
    outlines: dict[str, list[str]] = {}
    traces: dict[str, list[str]] = {}
    for lean in (True, False):
        journal: Journal = []
        clock = SimClock()
        root = yaml_tree(rules, root_spec, journal, clock, lean=lean)
        tick: Callable[[], object] = root.tick_once
        if through_tree:
            tick = (bt_lean.behaviour_tree(root) if lean
                    else py_trees.trees.BehaviourTree(root)).tick
        key = "yaml-lean" if lean else "yaml-stock"
        outlines[key] = outline(root)
        traces[key] = ticked(root, tick, steps, clock, journal)
    journal = []
    clock = SimClock()
    hand = by_hand(doc, Call(doc.top, tuple(doc.top_args.items())), {}, journal)
    outlines["hand"] = outline(hand)
    with mock.patch.object(decorators, "time", SimpleNamespace(monotonic=clock)):
        traces["hand"] = ticked(hand, hand.tick_once, steps, clock, journal)
    return Runs(outlines, traces)


def assert_identical(runs: Runs) -> None:
    assert runs.outlines["yaml-lean"] == runs.outlines["hand"]
    assert runs.outlines["yaml-stock"] == runs.outlines["hand"]
    assert runs.traces["yaml-stock"] == runs.traces["hand"]
    assert runs.traces["yaml-lean"] == runs.traces["hand"]


@settings(max_examples=300, deadline=None)
@given(documents(), STEPS, st.booleans())
def test_yaml_compiled_trees_tick_as_the_tree_built_by_hand(doc: Doc, steps: list[float],
                                                            through_tree: bool) -> None:
    assert_identical(run_all(doc, steps, through_tree=through_tree))


# -- deterministic examples: what the strategy generates, written out -----------------------

# A small document of the kind the strategy draws: one LLB with a literal
# script, one with a parameter and a default, an HLB with a required bool
# parameter read by a condition, and a top HLB using them all, H0 with an argument.
SMALL_YAML = """\
version: 1
kind: behaviours
llb:
  L0:
    action: scripted
    with: {script: RS}
  L1:
    params: {s: {kind: str, default: F}}
    action: scripted
    with: {script: $s}
hlb:
  H0:
    params: {flag: bool}
    tree:
      selector:
        memory: false
        children:
          - condition: $flag
          - L1: {s: RRS}
  H1:
    tree:
      sequence:
        memory: true
        children:
          - L0
          - H0: {flag: false}
          - retry: {attempts: 2, child: L1}
"""
SMALL = Doc(
    llbs={"L0": Llb("RS"), "L1": Llb(None, Decl("str", "F"))},
    hlbs={
        "H0": Hlb(Comp("selector", (Cond("$flag"), Call("L1", (("s", "RRS"),)))),
                  {"flag": Decl("bool", short=True)}),
        "H1": Hlb(Comp("sequence", (Call("L0"), Call("H0", (("flag", False),)),
                                    Deco("retry", Call("L1"), 2)), memory=True)),
    },
)


def test_small_document_is_what_the_strategy_writes() -> None:
    assert yaml.safe_load(to_yaml(SMALL)) == yaml.safe_load(SMALL_YAML)


def test_small_document_ticks_as_by_hand() -> None:
    runs = run_all(SMALL, [1.0] * 6, text=SMALL_YAML)
    assert_identical(runs)
    # Nodes in walk order: 0 H1 (sequence, memory), 1 L0 (RS), 2 H0 (selector),
    # 3 $flag (false), 4 L1 (RRS), 5 retry, 6 L1 (F). L0 runs, then succeeds; H0's
    # L1 runs twice, then succeeds; the retry's child fails: RUNNING after the first
    # failure, FAILURE after the second, which fails H1; then H1 starts over, and
    # L0's script, cycling, says RUNNING again.
    assert runs.outlines["hand"] == [
        "Sequence H1", "  leaf L0", "  Selector H0", "    leaf $flag", "    leaf L1",
        "  Retry retry", "    leaf L1"]
    statuses = [line.split(" | ")[0] for line in runs.traces["hand"]]
    assert statuses == ["t0 RRIIIII", "t1 RSRFRII", "t2 RSRFRII", "t3 RSSFSRF",
                        "t4 FSSFSFF", "t5 RRIIIII"]
    assert runs.traces["hand"][5].split(" | ")[1] == (
        "1.terminate(SUCCESS->INVALID) 3.terminate(FAILURE->INVALID) "
        "4.terminate(SUCCESS->INVALID) 6.terminate(FAILURE->INVALID) "
        "1.initialise() 1.update()=RUNNING")


# Every composite (memory true and false, both parallel policies, synchronise
# given and not), every decorator kind, HLB-to-HLB references with arguments
# passed on ($p, $flag) or left to defaults, an inline action, optional names.
FULL_YAML = """\
version: 1
kind: behaviours
llb:
  L0:
    params: {s: str}
    action: scripted
    with: {script: $s}
  L1:
    action: scripted
    with: {script: SFR}
hlb:
  H0:
    params:
      p: {kind: str, default: RRRRF}
      flag: {kind: bool, default: true}
    tree:
      parallel:
        policy: success_on_all
        synchronise: false
        children:
          - timeout: {seconds: 1.5, child: {L0: {s: $p}}}
          - inverter: {condition: not $flag}
          - one_shot: L1
  H1:
    params: {p: str}
    tree:
      fallback:
        name: either
        memory: true
        children:
          - repeat: {times: 2, child: {action: scripted, with: {script: $p}, name: act}}
          - failure_is_success: {L0: {s: F}}
          - failure_is_running: {L0: {s: FS}}
  H2:
    params: {flag: {kind: bool}}
    tree:
      sequence:
        memory: false
        children:
          - parallel:
              policy: success_on_one
              children:
                - H0: {}
                - H1: {p: SRF}
          - selector:
              memory: false
              children:
                - success_is_failure: L1
                - running_is_failure: {L0: {s: R}}
                - running_is_success: {L0: {s: RF}}
                - success_is_running: {L0: {s: FFS}}
                - H0: {p: RS, flag: $flag}
          - retry: {attempts: 3.0, child: {L0: {s: FFS}}}
"""
FULL = Doc(
    llbs={"L0": Llb(None, Decl("str", short=True)), "L1": Llb("SFR")},
    hlbs={
        "H0": Hlb(Comp("parallel", (
            Deco("timeout", Call("L0", (("s", Arg("p")),)), 1.5),
            Deco("inverter", Cond("not $flag")),
            Deco("one_shot", Call("L1")),
        ), policy="success_on_all", synchronise=False),
            {"p": Decl("str", "RRRRF"), "flag": Decl("bool", True)}),
        "H1": Hlb(Comp("fallback", (
            Deco("repeat", Inline(Arg("p"), "act"), 2),
            Deco("failure_is_success", Call("L0", (("s", "F"),))),
            Deco("failure_is_running", Call("L0", (("s", "FS"),))),
        ), memory=True, label="either"), {"p": Decl("str", short=True)}),
        "H2": Hlb(Comp("sequence", (
            Comp("parallel", (Call("H0", form="empty"), Call("H1", (("p", "SRF"),))),
                 policy="success_on_one"),
            Comp("selector", (
                Deco("success_is_failure", Call("L1")),
                Deco("running_is_failure", Call("L0", (("s", "R"),))),
                Deco("running_is_success", Call("L0", (("s", "RF"),))),
                Deco("success_is_running", Call("L0", (("s", "FFS"),))),
                Call("H0", (("p", "RS"), ("flag", Arg("flag")))),
            )),
            Deco("retry", Call("L0", (("s", "FFS"),)), 3.0),
        )), {"flag": Decl("bool")}),
    },
    top_args={"flag": False},
)


def test_full_document_is_what_the_strategy_writes() -> None:
    assert yaml.safe_load(to_yaml(FULL)) == yaml.safe_load(FULL_YAML)


def test_full_document_uses_every_composite_and_decorator() -> None:
    keys = {str(k) for k in _keys(yaml.safe_load(FULL_YAML)["hlb"])}
    assert set(COMPOSITE_KEYS) <= keys and set(spec.DECORATORS) <= keys


def _keys(data: Any) -> Iterator[Any]:
    if isinstance(data, dict):
        for k, v in data.items():
            yield k
            yield from _keys(v)
    elif isinstance(data, list):
        for v in data:
            yield from _keys(v)


@pytest.mark.parametrize("step", [0.0, 0.5, 1.0])
def test_full_document_ticks_as_by_hand(step: float) -> None:
    runs = run_all(FULL, [step] * 12, text=FULL_YAML)
    assert_identical(runs)
    # Position 3 is H0's timeout (1.5 s) over L0 playing RRRRF (position 4), 16 the
    # selector. At 1 s a tick, L0 is still RUNNING on the third tick, past the
    # deadline: the timeout fails and stops it (FAILURE over INVALID), which fails
    # the run before the selector is reached; at 0.5 s a tick (or with the clock
    # standing still) H1 wins the parallel first, and the selector runs.
    statuses = [line.split()[1] for line in runs.traces["hand"]]
    timed_out = [i for i, line in enumerate(statuses) if line[3:5] == "FI"]
    selected = [i for i, line in enumerate(statuses) if line[16] != "I"]
    assert (timed_out, selected) == (([2, 8], [5, 11]) if step == 1.0 else
                                     ([], [2, 5, 8, 11]))


# -- library problems found on the way ---------------------------------------------------------

CUSTOM_ONLY = """\
version: 1
kind: behaviours
llb:
  L0: {action: scripted, with: {script: RS}}
hlb:
  H0: {tree: {sequence: {memory: true, children: [L0, L0]}}}
"""


def test_a_file_of_custom_primitives_can_be_checked() -> None:
    # check_rules takes the registry of actions, as Expander and compile_robot do.
    sink = Diagnostics()
    rules = check_rules("custom.yaml", sink, text=CUSTOM_ONLY, plugins=PLUGINS)
    assert [d.format() for d in sink.items] == []
    assert rules is not None
    assert Expander(rules.behaviours, Diagnostics(), actions=ACTIONS).expand("H0") is not None


def test_an_unknown_primitive_is_reported_once() -> None:
    # Condition errors are reported once (rules.py compiles each condition once);
    # an LLB's are not, and a file with one typo lists it over and over.
    text = CUSTOM_ONLY.replace("scripted", "wiat").replace("{script: RS}", "{seconds: 1}")
    sink = Diagnostics()
    check_rules("typo.yaml", sink, text=text)
    assert [d.code for d in sink.items] == ["unknown-primitive"]


def test_the_name_of_a_composite_is_not_a_reference() -> None:
    # 'name' is not a reserved behaviour name, so the false edge H0 -> name shows
    # in `mapfocus graph` whenever a behaviour is called that.
    from mapfocus.viz.graphs import behaviour_graph

    rules = check(to_yaml(Doc({"L0": Llb("S"), "name": Llb("R")}, {"H0": Hlb(Comp(
        "sequence", (Call("L0"),), memory=True, label="main"))})))
    assert rules.behaviours.defs["H0"].uses() == ["L0"]
    assert sorted(behaviour_graph(rules.behaviours).edges()) == [("H0", "L0")]
