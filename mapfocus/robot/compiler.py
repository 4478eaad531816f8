"""Compile a robot's rules into its Selector and one genuine py_trees tree.

For each robot the compiler builds

* the :class:`~mapfocus.lang.selector.SelectorFSA`, whose decisions are
  computed apart from ticking and count their work;
* one py_trees tree whose root is a py_trees ``Selector`` (no memory) over
  one guarded branch per behaviour the FSA can trigger::

      robot r1 (selector)
        GET-ITEM         (sequence: decision is GET-ITEM?  -> GET-ITEM tree)
        BRING...@leader  (sequence: decision is ...@leader? -> the CB's leader tree)
        idle             (running)

  Switching decision is a priority interrupt of py_trees' own Selector: the
  branch that was RUNNING is stopped (terminated exactly once) and the new
  one starts from scratch.

The tree's blackboard keys live under ``/<robot id>/`` so that many robots'
trees coexist in one process (py_trees keeps one global store).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import py_trees
from py_trees.common import Access, Status

from mapfocus.bt.build import build_tree
from mapfocus.bt.lean import LeanBehaviour
from mapfocus.bt.lean import behaviour_tree as lean_tree
from mapfocus.bt.status import FAILURE as _FAILURE
from mapfocus.bt.status import RUNNING as _RUNNING
from mapfocus.bt.status import SUCCESS as _SUCCESS
from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.errors import ConfigError, MapFocusError
from mapfocus.lang import treespec as spec
from mapfocus.lang.behaviourfiles import Expander
from mapfocus.lang.conditions import Condition, WorkCounter, compile_condition
from mapfocus.lang.exprparams import BoundExpr, ExprValue, compile_expr
from mapfocus.lang.manifests import DEFAULT_ACTIONS, ActionRegistry
from mapfocus.lang.plugins import Plugins, bundle
from mapfocus.lang.rules import RuleSet
from mapfocus.lang.selector import Decision, SelectorFSA
from mapfocus.lang.variables import variable_kinds
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.robotstate import RobotState
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.actions import RobotContext, build_action
from mapfocus.robot.coop import RobotSessions

__all__ = [
    "DECISION_KEY",
    "ConditionLeaf",
    "CountedConditionLeaf",
    "DecisionCell",
    "DecisionIs",
    "Idle",
    "RobotBrain",
    "RobotView",
    "compile_robot",
    "condition_leaf",
    "robot_spec",
]

DECISION_KEY = "decision"


class RobotView:
    """What conditions read: the robot's focused map, its state, parameters and
    blackboard variables (a :class:`mapfocus.lang.conditions.ConditionView`).

    :meth:`objects` keeps, per type, the tuple it last gave with the focused
    map and that type's version
    (:meth:`~mapfocus.model.focusedmap.FocusedMap.type_version`) it was read
    at, and gives it again while both are unchanged: ``of_type`` can only
    differ across versions where ``type_version`` differs, so the objects
    (and their order) are the same, without a new tuple per condition per tick.
    """

    __slots__ = ("_ctx", "_kept", "_params")

    def __init__(self, ctx: RobotContext, params: Mapping[str, Any] | None = None) -> None:
        self._ctx = ctx
        self._params = dict(params or {})
        # type -> (focused map, its type_version, the objects read then).
        self._kept: dict[str, tuple[FocusedMap, int, tuple[WorldObject, ...]]] = {}

    @property
    def context(self) -> RobotContext:
        return self._ctx

    @property
    def state(self) -> RobotState:
        return self._ctx.state()

    def objects(self, type_name: str) -> tuple[WorldObject, ...]:
        fm = self._ctx.focused_map
        version = fm.type_version(type_name)
        kept = self._kept.get(type_name)
        if kept is not None and kept[0] is fm and kept[1] == version:
            return kept[2]
        objs = tuple(fm.of_type(type_name))
        self._kept[type_name] = (fm, version, objs)
        return objs

    def param(self, name: str) -> Any:
        return self._params.get(name)

    def variable(self, name: str) -> Any:
        # The robot's own store (RobotContext.variables): never another robot's.
        return self._ctx.variables.get(name)

    def message(self, name: str) -> Any:
        return None  # trees read no message: only protocols' transitions do

    def with_params(self, params: Mapping[str, Any]) -> RobotView:
        return RobotView(self._ctx, params)


class ConditionLeaf(LeanBehaviour):
    """SUCCESS while the condition holds, FAILURE otherwise (never RUNNING).

    A condition that reads nothing of the robot's state nor any variable and
    calls built-in functions only (:attr:`Condition.pure`, not
    :attr:`Condition.reads_state`, no :attr:`Condition.variables_used`:
    ``$leading``, ``any item where held_by == none``) is a function of what
    its :class:`RobotView` gives it: fixed parameters, and the
    focused map's objects of the types it quantifies over. Its result is
    therefore kept with the versions of those types
    (:meth:`~mapfocus.model.focusedmap.FocusedMap.type_version`) and only computed
    again when one of them changed: the same statuses for less work.
    Conditions reading the state are computed every tick (the state changes
    with every clock reading, so a kept result would hardly ever be reused).

    Under bounded computation the leaf is a :class:`CountedConditionLeaf`
    (:func:`condition_leaf` picks it), so that free computation pays nothing
    for counting.
    """

    __slots__ = ("_ctx", "_kept", "_kept_map", "_kept_versions", "_types", "condition",
                 "view")

    def __init__(self, name: str, condition: Condition, view: RobotView) -> None:
        super().__init__(name)
        self.condition, self.view = condition, view
        self._ctx = view.context
        #: The types whose versions the kept result depends on; None: keep nothing.
        self._types: tuple[str, ...] | None = (
            tuple(sorted(condition.types_used))
            if condition.pure and not condition.reads_state and not condition.variables_used
            else None)
        # The kept result, and the map and type versions it was computed from.
        self._kept: Status | None = None
        self._kept_map: FocusedMap | None = None
        self._kept_versions: int | tuple[int, ...] = 0

    def update(self) -> Status:
        types = self._types
        if types is None:
            return _SUCCESS if self.condition.test(self.view) else _FAILURE
        if not types:  # parameters only: the value never changes
            if self._kept is None:
                self._kept = _SUCCESS if self.condition.test(self.view) else _FAILURE
            return self._kept
        fm = self._ctx.focused_map
        versions = (fm.type_version(types[0]) if len(types) == 1 else
                    tuple([fm.type_version(t) for t in types]))
        if self._kept is not None and fm is self._kept_map and versions == self._kept_versions:
            return self._kept
        status = _SUCCESS if self.condition.test(self.view) else _FAILURE
        self._kept, self._kept_map, self._kept_versions = status, fm, versions
        return status



class CountedConditionLeaf(ConditionLeaf):
    """A :class:`ConditionLeaf` under bounded computation: every tick charges
    the robot's tally (``ctx.work``) what evaluating the condition in
    reference order examines -- one condition and the objects its
    quantifiers look at -- *also* when the result is a kept one: the work is
    kept with the status and charged again, so keeping results saves real
    time and changes nothing simulated. The statuses are the same."""

    __slots__ = ("_kept_work", "_work")

    def __init__(self, name: str, condition: Condition, view: RobotView) -> None:
        super().__init__(name, condition, view)
        work = self._ctx.work
        if work is None:
            raise MapFocusError(f"{name}: a counted condition needs the robot's work tally")
        self._work: WorkCounter = work
        #: The work of the kept result: (conditions, objects).
        self._kept_work = (0, 0)

    def update(self) -> Status:
        work = self._work
        types = self._types
        if types is not None and self._kept is not None:
            fm = self._ctx.focused_map
            if not types or (fm is self._kept_map and self._versions(fm, types)
                             == self._kept_versions):
                work.conditions += self._kept_work[0]
                work.objects += self._kept_work[1]
                return self._kept
        before = (work.conditions, work.objects)
        status = _SUCCESS if self.condition.test(self.view, work) else _FAILURE
        if types is not None:
            fm = self._ctx.focused_map
            self._kept_work = (work.conditions - before[0], work.objects - before[1])
            self._kept = status
            if types:
                self._kept_map, self._kept_versions = fm, self._versions(fm, types)
        return status

    @staticmethod
    def _versions(fm: FocusedMap, types: tuple[str, ...]) -> int | tuple[int, ...]:
        return (fm.type_version(types[0]) if len(types) == 1 else
                tuple([fm.type_version(t) for t in types]))


def condition_leaf(name: str, condition: Condition, view: RobotView) -> ConditionLeaf:
    """The condition leaf of a robot: counted when its context has a work tally
    (bounded computation), else the plain leaf (free computation counts nothing)."""
    if view.context.work is None:
        return ConditionLeaf(name, condition, view)
    return CountedConditionLeaf(name, condition, view)


class DecisionCell:
    """The robot's committed decision, shared by its guards.

    The decision is also written to the robot's blackboard (``/<id>/decision``)
    for inspection; the guards read this cell because a py_trees blackboard
    read costs more than the rest of a guard's tick.
    """

    __slots__ = ("key",)

    def __init__(self) -> None:
        self.key = ""


class DecisionIs(LeanBehaviour):
    """SUCCESS when the robot's current decision is ``key``."""

    __slots__ = ("cell", "key")

    def __init__(self, key: str, cell: DecisionCell) -> None:
        super().__init__(f"decision is {key}?")
        self.key, self.cell = key, cell

    def update(self) -> Status:
        return _SUCCESS if self.cell.key == self.key else _FAILURE


class Idle(LeanBehaviour):
    """RUNNING, doing nothing: the robot's branch when no rule fires."""

    def update(self) -> Status:
        return _RUNNING


@dataclass
class RobotBrain:
    """One robot's compiled Selector and behaviour tree."""

    robot_id: str
    selector: SelectorFSA
    tree: py_trees.trees.BehaviourTree
    view: RobotView
    blackboard: py_trees.blackboard.Client
    cell: DecisionCell
    last: Decision | None = None
    #: The protocols declared ``always: true``, with the parameters the CBs give them:
    #: run at every tick, whatever behaviour the tree runs.
    always: tuple[tuple[str, dict[str, float]], ...] = ()
    # The blackboard's storage key of the decision (namespace and remapping
    # resolved), found on the first commit: see commit_key.
    _decision_name: str | None = field(default=None, init=False, repr=False)

    def decide(self) -> Decision:
        """Compute a decision from the focused map (does not tick)."""
        self.last = self.selector.decide(self.view)
        return self.last

    def commit(self, decision: Decision) -> None:
        """Make ``decision`` the one the tree runs (a simulation may delay this
        by the time bounded on-board computing would need)."""
        self.commit_key(decision.key)
        # The game's choice (``choose:``) is what the answering primitives act on.
        self.view.context.choice = decision.choice

    def commit_key(self, key: str) -> None:
        """Switch the tree to the branch ``key`` (``BEHAVIOUR`` or ``CB@role``).

        The robot's state then carries the behaviour (without the role; None
        when idle): the ``behaviour_in`` metric and ``me.behaviour`` read it.
        """
        # Fast path: a decision mostly repeats the last one, and py_trees' set
        # (permission check, name resolution) costs more than the rest of the
        # commit. When the storage already holds this very string and no
        # activity stream records writes, the write would change nothing
        # observable, so it is skipped: the blackboard ends in the same state.
        board = py_trees.blackboard.Blackboard
        name = self._decision_name
        current = board.storage.get(name) if name is not None else None
        if board.activity_stream is not None or type(current) is not str or current != key:
            self.blackboard.set(DECISION_KEY, key)
            if name is None:
                client = self.blackboard
                name = self._decision_name = client.remappings[
                    board.absolute_name(client.namespace, DECISION_KEY)]
        self.cell.key = key
        self.view.context.behaviour = key.partition("@")[0] or None

    def tick(self) -> None:
        if self.always:
            sessions = RobotSessions.of(self.view.context)
            for name, params in self.always:
                sessions.session(name, params)
                sessions.pump(name)
        self.tree.tick()

    def step(self) -> Decision:
        """Decide, commit and tick at once (no computation delay)."""
        decision = self.decide()
        self.commit(decision)
        self.tick()
        return decision


def compile_robot(rules: RuleSet, ctx: RobotContext, *, lean: bool = True,
                  plugins: Plugins | None = None,
                  actions: ActionRegistry | None = None) -> RobotBrain:
    """Build ``ctx.robot_id``'s brain from ``rules`` (which must hold a selector).

    ``plugins`` builds the action leaves and compiles the condition leaves:
    pass the bundle the rules were loaded with (default: the built-ins and
    the installed plugins; ``actions=`` is deprecated).
    """
    plugins = bundle(plugins, caller="compile_robot", actions=actions)
    if rules.selector is None:
        raise MapFocusError(f"{rules.path}: no 'selector:' section to compile")
    sink = Diagnostics()
    view = RobotView(ctx)
    cell = DecisionCell()
    cache: dict[tuple[str, str], Condition] = {}
    variables = variable_kinds(rules.variables)
    # Every robot starts from the declared defaults, in a store of its own.
    for name, decl in rules.variables.items():
        ctx.variables.setdefault(name, decl.default)
    ctx.protocols, ctx.variable_kinds = rules.behaviours.protocols, variables

    def make_leaf(leaf: spec.Leaf) -> py_trees.behaviour.Behaviour:
        if leaf.key == _DECISION:
            return DecisionIs(str(leaf.params["key"]), cell)
        if leaf.key == _IDLE:
            return Idle(leaf.name)
        if leaf.kind == "action":
            return build_action(plugins.actions, leaf.key, leaf.name, ctx,
                                _bind_exprs(leaf.params, bind))
        params = dict(leaf.params)
        kinds = {k: _kind_of(v) for k, v in params.items()}
        key = (leaf.key, repr(sorted(kinds.items())))
        if key not in cache:
            compiled = compile_condition(leaf.key, origin=leaf.mark or Mark("<compiled>"),
                                         style=None, types=rules.types, params=kinds,
                                         variables=variables,
                                         functions=plugins.conditions, diagnostics=sink)
            if compiled is None:
                raise ConfigError(sink.sorted())
            cache[key] = compiled
        return condition_leaf(leaf.name, cache[key], view.with_params(params))

    exprs: dict[tuple[str, str | None, str], Condition] = {}

    def bind(value: ExprValue) -> BoundExpr:
        """An expression argument, compiled once per text, bound to this robot."""
        key = (value.text, value.result, repr(sorted(value.params.items())))
        if key not in exprs:
            compiled = compile_expr(value, rules.types, variables,
                                    functions=plugins.conditions, diagnostics=sink)
            if compiled is None:
                raise ConfigError(sink.sorted())
            exprs[key] = compiled
        return BoundExpr(exprs[key], view.with_params(value.bindings), ctx.work)

    root = build_tree(robot_spec(rules, ctx.robot_id, actions=plugins.actions),
                      make_leaf=make_leaf, clock=ctx.now, lean=lean)
    bb = ctx.blackboard("selector")
    bb.register_key(DECISION_KEY, access=Access.WRITE)
    bb.set(DECISION_KEY, "")
    # lean.behaviour_tree is a py_trees BehaviourTree (a subclass) that lets
    # lean nodes skip py_trees' per-node bookkeeping when nobody watches.
    tree = lean_tree(root) if lean else py_trees.trees.BehaviourTree(root)
    selector = SelectorFSA(rules.selector, counter_factory=WorkCounter)
    return RobotBrain(ctx.robot_id, selector, tree, view, bb, cell,
                      always=_always_protocols(rules))


_DECISION, _IDLE = "__decision_is__", "__idle__"


def robot_spec(rules: RuleSet, robot_id: str = "robot", *,
               actions: ActionRegistry = DEFAULT_ACTIONS) -> spec.Node:
    """The whole tree of a robot running ``rules``, as a spec (drawable, buildable)."""
    sink = Diagnostics()
    expander = Expander(rules.behaviours, sink, actions=actions)
    branches: list[spec.Node] = []
    for key, behaviour, role in _branches(rules):
        d = rules.behaviours.defs[behaviour]
        body = expander.role_spec(d, role) if role else expander.expand(behaviour)
        if body is None:
            raise ConfigError(sink.sorted())
        guard = spec.Leaf(f"decision is {key}?", "action", _DECISION, {"key": key})
        branches.append(spec.Composite(key, "sequence", (guard, body), memory=False))
    branches.append(spec.Leaf("idle", "action", _IDLE))
    return spec.Composite(f"robot {robot_id}", "selector", tuple(branches), memory=False)


def _branches(rules: RuleSet) -> list[tuple[str, str, str | None]]:
    """(decision key, behaviour, role) for every rule of the FSA, in file order."""
    assert rules.selector is not None
    seen: dict[str, tuple[str, str, str | None]] = {}
    for state in rules.selector.states.values():
        for rule in state.rules:
            key = rule.run if rule.role is None else f"{rule.run}@{rule.role}"
            seen.setdefault(key, (key, rule.run, rule.role))
    return list(seen.values())


def _bind_exprs(params: Mapping[str, Any],
                bind: Callable[[ExprValue], BoundExpr]) -> Mapping[str, Any]:
    """``params`` with every expression argument, alone or as a value of a
    mapping argument (``fields:`` of ``send``), bound to the robot."""
    if not any(isinstance(v, ExprValue | dict) for v in params.values()):
        return params
    out: dict[str, Any] = {}
    for k, v in params.items():
        if isinstance(v, ExprValue):
            v = bind(v)
        elif isinstance(v, dict):
            v = {f: bind(x) if isinstance(x, ExprValue) else x for f, x in v.items()}
        out[k] = v
    return out


def _always_protocols(rules: RuleSet) -> tuple[tuple[str, dict[str, float]], ...]:
    """The protocols a robot runs at every tick, each with the parameters a CB
    that uses it gives (validate checks that CBs sharing one agree)."""
    given: dict[str, dict[str, float]] = {}
    for d in rules.behaviours.defs.values():
        use = d.protocol.get("use") if d.layer == "cb" else None
        if isinstance(use, str):
            given.setdefault(use, {k: float(v) for k, v in (d.protocol.get("with") or {}).items()})
    return tuple((name, given.get(name, {})) for name, p in rules.behaviours.protocols.items()
                 if p.always)


def _kind_of(value: Any) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int | float):
        return "float"
    return "str"
