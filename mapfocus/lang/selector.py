"""The Selector: a finite-state automaton choosing one behaviour, winner-take-all.

Section 4.3 of the paper: the focused map is scanned and a set of boolean
conditions is set; on the basis of the verified conditions and of the
Selector's current state, one behaviour is triggered. In a rule file::

    conditions:                       # named conditions, reusable
      holding: "me.holding != none"
      help_called: "any communication where kind == 'help_call' and sender != me.id"
    selector:
      initial: searching
      states:
        searching:
          rules:                      # priority list: the first true one wins
            - {when: help_called, run: BRING-ITEM-TO-HOME, role: supporter}
            - {run: GET-ITEM}         # no 'when': always
          transitions:                # checked first; the first true one fires
            - {when: holding, to: carrying}
        carrying:
          rules:
            - {run: BRING-ITEM-TO-HOME, role: leader}
          transitions:
            - {when: "not holding", to: searching}

``when`` is a named condition, ``not`` and a named condition, or an
expression of :mod:`mapfocus.lang.conditions`. A decision
(:meth:`SelectorFSA.decide`) is computed apart from ticking the chosen
behaviour, and returns the work it counted (conditions and objects
evaluated), so that a simulation can charge it the time bounded on-board
computing needs while the current behaviour goes on.

Checked before anything runs: unknown behaviours, roles and conditions,
states that cannot be reached from ``initial`` or cannot be left (a state
with no transitions is allowed only when declared ``final: true``), rules
that can never fire because an unconditional rule comes before them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Final, Protocol

import networkx as nx

from mapfocus._compat import deprecated_names
from mapfocus.diagnostics import Diagnostics, Mark, did_you_mean
from mapfocus.lang.schema import (
    Bool,
    Field,
    Float,
    List,
    Map,
    MapOf,
    OneOf,
    Str,
    check_keys,
    validate,
)
from mapfocus.lang.yamlsource import MapNode, Node, ScalarNode, SeqNode
from mapfocus.model.objecttypes import ObjectType

if TYPE_CHECKING:
    from mapfocus.lang.compute import Work

__all__ = [
    "CHOICE",
    "OPTIONS",
    "RULE",
    "SELECTOR",
    "STATE",
    "TRANSITION",
    "Choice",
    "CompiledCondition",
    "ConditionCompiler",
    "Decision",
    "Guard",
    "Rule",
    "SelectorContext",
    "SelectorFSA",
    "SelectorSpec",
    "State",
    "Transition",
    "parse_selector",
]


class CompiledCondition(Protocol):
    """What the Selector needs of a compiled condition (:mod:`mapfocus.lang.conditions`)."""

    text: str

    def test(self, view: Any, counter: Any = None) -> bool: ...


ConditionCompiler = Callable[[str, ScalarNode, str], CompiledCondition | None]


@dataclass(frozen=True)
class Guard:
    """A ``when``: the name it was written with and the compiled condition."""

    label: str
    condition: CompiledCondition
    mark: Mark


@dataclass(frozen=True)
class Choice:
    """``choose:`` on a rule: the game among me and the mates in my focused map.

    ::

        choose:
          players: robot where robot_type == "carrier"   # (optional) which mates play
          options: {type: communication, where: "kind == 'help_call' and age < 3"}
          utility: {closer: position}   # minus the distance to the option's `position`
          threshold: -20                # (optional) worth less than this: choose none

    Players are me and the idle robots in my focused map (not holding an
    item, not the sender of an option) that pass the ``players`` filter, a
    condition on the robot object (``robot where EXPR``; I always play: the
    rule is in my own rules). Options are the focused objects of ``type``
    that pass ``where``; each option takes one player. ``utility(player,
    option)`` is either ``{closer: ATTR}``, minus the distance from the player
    to the option's point attribute (``location`` for where the object is),
    or an expression of the condition language (a number) in which bare names
    are the option's fields and attributes, as in ``where``, and ``outer.NAME``
    the player's (a robot object; I am one too, with my pose and held item),
    e.g. ``"-dist(x, y, outer.x, outer.y)"``, which is ``{closer: location}``.
    A utility that is none or nan makes the pair inadmissible. The game
    is solved by :func:`mapfocus.lang.game.solve` (greedy stable assignment, ties by
    utility, then robot id, then option id: see that module for why). The rule
    fires only if the solution gives *me* an option; the decision carries it,
    and the work counted (filter evaluations plus the solver's work).
    """

    type: str
    where: CompiledCondition | None
    attribute: str
    threshold: float
    mark: Mark
    players: CompiledCondition | None = None  # ``any robot where FILTER``
    utility: Callable[[Any, Any, Any], Any] | None = None  # fn(ctx, option, player)

    def play(self, view: Any) -> tuple[str | None, Work]:
        """My option (None: the game gives me none) and the work it took, by
        kind: one ``object`` per option examined, one ``condition`` per
        ``players:`` filter evaluated, and the solver's ``evaluations`` and
        ``comparisons`` (:class:`~mapfocus.lang.game.Assignment`)."""
        from mapfocus.lang.compute import Work
        from mapfocus.lang.conditions.evaluation import OneObjectView
        from mapfocus.lang.game import solve
        from mapfocus.model.space import Point, distance2d

        state = view.state
        if self.utility is not None:
            return self._play_expression(view)
        work = Work()
        options: dict[str, Point] = {}
        for obj in view.objects(self.type):
            work.objects += 1
            if self.where is not None and not self.where.test(OneObjectView(obj, state)):
                continue
            where = obj.location if self.attribute == "location" else \
                obj.attributes.get(self.attribute)
            if isinstance(where, tuple | list) and len(where) in (2, 3):
                where = Point(*where)
            if isinstance(where, Point):
                options[obj.id] = where
        if not options:
            return None, work
        # Players: me and the idle mates I see; a mate that holds an item, or
        # that sent one of the options (a caller), cannot take one.
        senders = {view_obj.attributes.get("sender") for view_obj in view.objects(self.type)
                   if view_obj.id in options}
        players: dict[str, Point] = {state.robot_id: state.pose}
        mates, filtered = self._mates(view, senders)
        players.update((robot.id, robot.location) for robot in mates)
        work.conditions += filtered
        result = solve(players, options,
                       lambda p, o: -distance2d(players[p], options[o]),
                       threshold=self.threshold)
        work.evaluations, work.comparisons = result.evaluations, result.comparisons
        return result.choice(state.robot_id), work

    def _mates(self, view: Any, senders: set[Any]) -> tuple[list[Any], int]:
        """The mates I see that may play, in the view's order: located, not me,
        not a caller (a sender of an option), holding nothing, and passing the
        ``players:`` filter if there is one; with the filter evaluations counted."""
        from mapfocus.lang.conditions.evaluation import OneObjectView
        from mapfocus.model.space import Point

        state, mates, work = view.state, [], 0
        for robot in view.objects("robot"):
            if not isinstance(robot.location, Point) or robot.id == state.robot_id \
                    or robot.id in senders or robot.attributes.get("holding") is not None:
                continue
            if self.players is not None:
                work += 1
                if not self.players.test(OneObjectView(robot, state)):
                    continue
            mates.append(robot)
        return mates, work

    def _play_expression(self, view: Any) -> tuple[str | None, Work]:
        """The game with a utility expression: the same players and tie-breaks,
        options need no point, ``utility(p, o)`` is the expression's value."""
        from mapfocus.lang.compute import Work
        from mapfocus.lang.conditions.evaluation import Ctx, OneObjectView
        from mapfocus.lang.game import solve
        from mapfocus.model.worldobject import WorldObject

        assert self.utility is not None
        state, work = view.state, Work()
        options = {}
        for obj in view.objects(self.type):
            work.objects += 1
            if self.where is None or self.where.test(OneObjectView(obj, state)):
                options[obj.id] = obj
        if not options:
            return None, work
        senders = {o.attributes.get("sender") for o in options.values()}
        # I am a player as a robot object too, so that outer.x, outer.holding ... read me.
        players = {state.robot_id: WorldObject(state.robot_id, "robot", state.pose,
                                               {"holding": state.held_item},
                                               timestamp=state.time, source="self")}
        mates, filtered = self._mates(view, senders)
        players.update((robot.id, robot) for robot in mates)
        work.conditions += filtered
        ctx, fn = Ctx(view, None), self.utility

        def utility(p: str, o: str) -> float:
            value = fn(ctx, options[o], players[p])
            # none, nan or a non-number: worth nothing, never taken
            if isinstance(value, bool) or not isinstance(value, int | float) or value != value:
                return -math.inf
            return float(value)

        result = solve(players, options, utility, threshold=self.threshold)
        work.evaluations, work.comparisons = result.evaluations, result.comparisons
        return result.choice(state.robot_id), work


@dataclass(frozen=True)
class Rule:
    """``when -> run`` (in ``role`` for a CB); ``when`` None means always."""

    when: Guard | None
    run: str
    role: str | None
    mark: Mark
    choose: Choice | None = None


@dataclass(frozen=True)
class Transition:
    when: Guard
    to: str
    mark: Mark


@dataclass
class State:
    name: str
    mark: Mark
    rules: list[Rule] = field(default_factory=list)
    transitions: list[Transition] = field(default_factory=list)
    final: bool = False


@dataclass
class SelectorSpec:
    """The automaton as declared."""

    initial: str
    states: dict[str, State]
    mark: Mark

    def graph(self) -> nx.MultiDiGraph:
        """States as nodes, transitions as edges labelled with their conditions."""
        g = nx.MultiDiGraph()
        for s in self.states.values():
            g.add_node(s.name, initial=s.name == self.initial, final=s.final,
                       behaviours=[r.run for r in s.rules])
        for s in self.states.values():
            for t in s.transitions:
                if t.to in self.states:
                    g.add_edge(s.name, t.to, label=t.when.label)
        return g


@dataclass(frozen=True)
class Decision:
    """One decision of the Selector: what to run, why, and what it cost."""

    state: str
    behaviour: str | None
    role: str | None
    rule: int | None
    fired: str | None            # the transition taken this decision, if any
    conditions: Mapping[str, bool]
    work_conditions: int
    work_objects: int
    choice: str | None = None     # the option the game gave me (``choose:``)
    work_choices: int = 0         # all the games' work: the four fields below
    #: The games' work by kind: options examined, ``players:`` filters
    #: evaluated, utilities evaluated and the solver's comparisons.
    choice_objects: int = 0
    choice_conditions: int = 0
    choice_evaluations: int = 0
    choice_comparisons: int = 0

    @property
    def work(self) -> int:
        """All the work counted: conditions, objects examined, joint choices."""
        return self.work_conditions + self.work_objects + self.work_choices

    def tally(self) -> Work:
        """The work by kind (:class:`~mapfocus.lang.compute.Work`), what the
        costs of a scenario's ``compute:`` section price; its total is :attr:`work`.

        >>> d = Decision("s", None, None, None, None, {}, 2, 5, None, 9, 3, 0, 2, 4)
        >>> t = d.tally()
        >>> t.conditions, t.objects, t.evaluations, t.comparisons, t.total == d.work
        (2, 8, 2, 4, True)
        """
        from mapfocus.lang.compute import Work

        return Work(self.work_conditions + self.choice_conditions,
                    self.work_objects + self.choice_objects,
                    self.choice_evaluations, self.choice_comparisons)

    @property
    def key(self) -> str:
        """The behaviour (and role) as one string: what the tree switches on."""
        if self.behaviour is None:
            return ""
        return self.behaviour if self.role is None else f"{self.behaviour}@{self.role}"


class SelectorFSA:
    """The running automaton of one robot (the Selector of the paper, section 4.3).

    Named for what it is: a finite-state automaton, not the py_trees
    composite :class:`py_trees.composites.Selector` (:mod:`mapfocus.bt.lean` has both)."""

    def __init__(self, spec: SelectorSpec, *, counter_factory: Callable[[], Any]) -> None:
        self.spec = spec
        self.state = spec.initial
        self._counter_factory = counter_factory

    def reset(self) -> None:
        self.state = self.spec.initial

    def decide(self, view: Any) -> Decision:
        """Fire at most one transition, then pick the first rule whose guard holds."""
        counter = self._counter_factory()
        values: dict[str, bool] = {}

        def holds(g: Guard) -> bool:
            if g.label not in values:
                values[g.label] = g.condition.test(view, counter)
            return values[g.label]

        fired = None
        for t in self.spec.states[self.state].transitions:
            if holds(t.when):
                fired = f"{self.state} -> {t.to}"
                self.state = t.to
                break
        state = self.spec.states[self.state]
        games: Work | None = None
        for i, rule in enumerate(state.rules):
            if rule.when is not None and not holds(rule.when):
                continue
            choice = None
            if rule.choose is not None:
                choice, work = rule.choose.play(view)
                if games is None:
                    games = work
                else:
                    games.add(work)
                if choice is None:
                    continue  # the game gives this role to a mate, not to me
            return Decision(self.state, rule.run, rule.role, i, fired, values,
                            counter.conditions, counter.objects, choice, *_games(games))
        return Decision(self.state, None, None, None, fired, values, counter.conditions,
                        counter.objects, None, *_games(games))


def _games(work: Work | None) -> tuple[int, int, int, int, int]:
    """``Decision``'s game fields: the total, then objects, conditions,
    evaluations and comparisons."""
    if work is None:
        return 0, 0, 0, 0, 0
    return (work.total, work.objects, work.conditions, work.evaluations, work.comparisons)


# -- the grammar, declared once ------------------------------------------------------------
# parse_selector reads the section by hand (guards compile against the rule
# set's conditions and types), but takes every key it accepts from these
# declarations, which mapfocus.lang.jsonschemas renders for editors.

_WHEN = Str()
OPTIONS = Map({
    "type": Field(Str(), required=True, doc="the object type of the options"),
    "where": Field(Str(), doc="condition each option must pass"),
}, name="options")
#: The utilities a game can use (one, so far), and what each one's argument is.
_UTILITIES: Final = {
    "closer": "a point attribute of the option, or location: utility is minus the "
              "distance from a player to it",
}
_UTILITY = OneOf(*(Map({name: Field(Str(), required=True, doc=doc)}, name=f"{name} utility")
                   for name, doc in _UTILITIES.items()))
CHOICE = Map({
    "players": Field(Str(), doc="which mates play: 'robot where <condition on the robot>' "
                                "(omitted: every idle mate); I always play"),
    "options": Field(OPTIONS, required=True),
    "utility": Field(OneOf(_UTILITY, Str()), required=True,
                     doc="{closer: ATTR}, or an expression (a number): bare names are the "
                         "option's, outer.NAME the player's"),
    "threshold": Field(Float(), default=-1e9, doc="options worth less are chosen by nobody"),
}, name="choose")
RULE = Map({
    "when": Field(_WHEN, doc="a named condition, 'not' and a named condition, or an "
                             "expression; left out: always"),
    "run": Field(Str(), required=True, doc="the behaviour to run"),
    "role": Field(Str(), doc="the role to run a CB in"),
    "choose": Field(CHOICE, doc="the game among me and my mates that picks an option"),
}, name="rule")
TRANSITION = Map({"when": Field(_WHEN, required=True), "to": Field(Str(), required=True)},
                 name="transition")
STATE = Map({
    "rules": Field(List(RULE, min_len=1), required=True,
                   doc="condition -> behaviour, by priority: the first true one wins"),
    "transitions": Field(List(TRANSITION), doc="checked first: the first true one fires"),
    "final": Field(Bool(), default=False, doc="true: a state that need not be left"),
    "doc": Field(Str()),
}, name="state")
#: The ``selector:`` section of a rule file.
SELECTOR = Map({
    "initial": Field(Str(), required=True, doc="the first state"),
    "states": Field(MapOf(STATE, min_len=1), required=True),
}, name="selector")


# -- parsing and checking -------------------------------------------------------------------
@dataclass
class SelectorContext:
    """What a selector section may refer to."""

    behaviours: Mapping[str, str]            # name -> layer
    roles: Mapping[str, tuple[str, ...]]     # CB name -> its roles
    named: Mapping[str, ScalarNode]          # named conditions
    compile: ConditionCompiler
    types: Mapping[str, Any] = field(default_factory=dict)  # object types, for ``choose``
    failed: frozenset[str] = frozenset()     # named conditions already reported broken


def parse_selector(node: Node, ctx: SelectorContext, sink: Diagnostics) -> SelectorSpec | None:
    """Check a ``selector:`` section and build its spec (None after errors)."""
    before = len(sink.items)
    if not isinstance(node, MapNode):
        sink.error(node.mark, "type", "'selector' is a mapping with 'initial' and 'states'",
                   key_path="selector")
        return None
    check_keys(node, SELECTOR, sink, "selector")
    states_node = node.get("states")
    if not isinstance(states_node, MapNode) or len(states_node) == 0:
        sink.error(_at(states_node, node), "missing-key",
                   "'selector.states' needs at least one state", key_path="selector.states")
        return None
    names = states_node.keys()
    initial = _initial(node, names, sink)
    guards: dict[str, Guard | None] = {}
    states: dict[str, State] = {}
    for name, body in states_node.items():
        key = states_node.key_node(name)
        states[name] = _state(name, body, key.mark if key else states_node.mark, names, ctx,
                              guards, sink)
    if initial is None or len(sink.items) > before:
        return None
    spec = SelectorSpec(initial, states, node.mark)
    _check_graph(spec, sink)
    return None if len(sink.items) > before else spec


def _initial(node: MapNode, names: list[str], sink: Diagnostics) -> str | None:
    init = node.get("initial")
    if init is None:
        sink.error(node.mark, "missing-key", "'selector.initial' names the first state",
                   key_path="selector.initial")
        return None
    value = getattr(init, "value", None)
    if value not in names:
        sink.error(init.mark, "unknown-state", f"unknown state {value!r}",
                   hint=did_you_mean(str(value), names), key_path="selector.initial")
        return None
    return str(value)


def _state(name: str, body: Node, mark: Mark, names: list[str], ctx: SelectorContext,
           guards: dict[str, Guard | None], sink: Diagnostics) -> State:
    where = f"selector.states.{name}"
    state = State(name, mark)
    if not isinstance(body, MapNode):
        sink.error(body.mark, "type", f"state '{name}' is a mapping with 'rules'", key_path=where)
        return state
    check_keys(body, STATE, sink, where)
    final = body.get("final")
    if final is None:
        state.final = bool(STATE.fields["final"].default)
    else:
        # Checked against the declaration, never read with bool(): the string
        # "false" would be true.
        value = validate(final, STATE.fields["final"].schema, sink, f"{where}.final")
        state.final = value is True
    rules = body.get("rules")
    if not isinstance(rules, SeqNode) or not rules.items:
        sink.error(_at(rules, body), "missing-key",
                   f"state '{name}' needs a non-empty 'rules' list (condition -> behaviour)",
                   key_path=f"{where}.rules")
    else:
        for i, r in enumerate(rules.items):
            rule = _rule(r, f"{where}.rules[{i}]", ctx, guards, sink)
            if rule is not None:
                state.rules.append(rule)
        _check_shadowing(state, where, sink)
    transitions = body.get("transitions")
    if isinstance(transitions, SeqNode):
        for i, t in enumerate(transitions.items):
            tr = _transition(t, f"{where}.transitions[{i}]", names, ctx, guards, sink)
            if tr is not None:
                state.transitions.append(tr)
    elif transitions is not None:
        sink.error(transitions.mark, "type", "'transitions' is a list",
                   key_path=f"{where}.transitions")
    return state


def _check_shadowing(state: State, where: str, sink: Diagnostics) -> None:
    for i, rule in enumerate(state.rules[:-1]):
        # A rule with a game (choose:) fires only when the game gives me an
        # option, so it does not always win, even with no 'when'.
        if rule.when is None and rule.choose is None:
            later = state.rules[i + 1]
            sink.error(later.mark, "unreachable-rule",
                       f"rule {i + 2} of state '{state.name}' can never fire: rule {i + 1} "
                       "has no 'when' and always wins", key_path=f"{where}.rules[{i + 1}]")
            return


def _guard(node: Node | None, where: str, ctx: SelectorContext, guards: dict[str, Guard | None],
           sink: Diagnostics) -> Guard | None:
    if not (isinstance(node, ScalarNode) and isinstance(node.value, str)):
        if node is not None:
            sink.error(node.mark, "type", "'when' is a condition name or an expression",
                       key_path=where)
        return None
    text = node.value.strip()
    negated = re.fullmatch(r"not\s+([A-Za-z_]\w*)", text)
    if negated and negated.group(1) in ctx.named:
        inner = _guard(ScalarNode(node.mark, negated.group(1), node.tag, node.style), where,
                       ctx, guards, sink)
        return None if inner is None else Guard(text, _Not(inner.condition), node.mark)
    if text in ctx.failed:
        # Reported where it is defined; keep the rule or transition, so the
        # automaton's shape is still checked without a cascade of errors.
        return Guard(text, _Broken(text), node.mark)
    if text in ctx.named:
        source, label = ctx.named[text], text
    elif text.isidentifier() and text not in ("true", "false"):
        sink.error(node.mark, "unknown-condition", f"unknown condition '{text}'",
                   hint=did_you_mean(text, ctx.named), key_path=where)
        return None
    else:
        source, label = node, text
    if label not in guards:
        compiled = ctx.compile(str(source.value), source, where)
        guards[label] = None if compiled is None else Guard(label, compiled, source.mark)
    g = guards[label]
    return None if g is None else Guard(g.label, g.condition, node.mark)


class _Broken:
    """Stands for a named condition that did not compile (never true)."""

    def __init__(self, text: str) -> None:
        self.text = text

    def test(self, view: Any, counter: Any = None) -> bool:
        return False


class _Not:
    """``not <named condition>`` in a ``when``."""

    def __init__(self, inner: CompiledCondition) -> None:
        self.inner = inner
        self.text = f"not ({inner.text})"

    def test(self, view: Any, counter: Any = None) -> bool:
        return not self.inner.test(view, counter)


def _rule(node: Node, where: str, ctx: SelectorContext, guards: dict[str, Guard | None],
          sink: Diagnostics) -> Rule | None:
    if not isinstance(node, MapNode):
        sink.error(node.mark, "type", "a rule is a mapping {when, run[, role]}", key_path=where)
        return None
    before = len(sink.items)
    check_keys(node, RULE, sink, where)
    if len(sink.items) > before:
        return None  # a misspelt key (e.g. 'if' for 'when') must not read as "always"
    run = node.get("run")
    name = getattr(run, "value", None)
    if run is None or not isinstance(name, str):
        sink.error(_at(run, node), "missing-key", "a rule needs 'run: <behaviour>'",
                   key_path=f"{where}.run")
        return None
    if name not in ctx.behaviours:
        sink.error(run.mark, "unknown-behaviour", f"unknown behaviour '{name}'",
                   hint=did_you_mean(name, ctx.behaviours), key_path=f"{where}.run")
        return None
    role = _role(node, name, where, ctx, sink)
    when_node = node.get("when")
    when = None if when_node is None else _guard(when_node, f"{where}.when", ctx, guards, sink)
    if when_node is not None and when is None:
        return None
    choose_node = node.get("choose")
    choose = None if choose_node is None else _choice(choose_node, f"{where}.choose", ctx, sink)
    if choose_node is not None and choose is None:
        return None
    return Rule(when, name, role, node.mark, choose)


def _choice(node: Node, where: str, ctx: SelectorContext, sink: Diagnostics) -> Choice | None:
    if not isinstance(node, MapNode):
        sink.error(node.mark, "type", "'choose' is a mapping {options, utility[, threshold]}",
                   key_path=where)
        return None
    before = len(sink.items)
    check_keys(node, CHOICE, sink, where)
    options = node.get("options")
    otype, filt = None, None
    if not isinstance(options, MapNode) or not isinstance(getattr(options.get("type"), "value",
                                                                   None), str):
        sink.error(_at(options, node), "missing-key",
                   "'choose.options' needs {type: <object type>[, where: <condition>]}",
                   key_path=f"{where}.options")
    else:
        check_keys(options, OPTIONS, sink, f"{where}.options")
        type_node = options.get("type")
        otype = str(type_node.value)  # type: ignore[union-attr]
        if otype not in ctx.types:
            sink.error(type_node.mark, "unknown-type",  # type: ignore[union-attr]
                       f"unknown object type '{otype}'", hint=did_you_mean(otype, ctx.types),
                       key_path=f"{where}.options.type")
        filt = _option_filter(options.get("where"), otype, f"{where}.options.where", ctx, sink)
    players = _players(node.get("players"), f"{where}.players", ctx, sink)
    utility_node = node.get("utility")
    expression = None
    if isinstance(utility_node, ScalarNode) and isinstance(utility_node.value, str):
        attribute: str | None = ""
        if otype is not None:
            expression = _utility_expression(utility_node, otype, f"{where}.utility", ctx, sink)
    else:
        attribute = _utility(utility_node, node, where, sink,
                             ctx.types.get(otype) if otype is not None else None)
    threshold = getattr(node.get("threshold"), "value", CHOICE.fields["threshold"].default)
    if isinstance(threshold, bool) or not isinstance(threshold, int | float):
        sink.error(_at(node.get("threshold"), node), "type", "'threshold' is a number",
                   key_path=f"{where}.threshold")
    if len(sink.items) > before or otype is None or attribute is None or (
            attribute == "" and expression is None):
        return None
    return Choice(otype, filt, attribute, float(threshold), node.mark, players, expression)


_PLAYERS = re.compile(r"(robots?)(?:\s+where\s+(.*))?", re.DOTALL)


def _players(node: Node | None, where: str, ctx: SelectorContext,
             sink: Diagnostics) -> CompiledCondition | None:
    """``players: robot where FILTER``, compiled as ``any robot where FILTER``
    (``robot`` alone: every idle mate, like no filter)."""
    if node is None:
        return None
    text = getattr(node, "value", None)
    match = _PLAYERS.fullmatch(text.strip()) if isinstance(text, str) else None
    if not isinstance(node, ScalarNode) or match is None:
        sink.error(node.mark, "choose-players", "'players' is 'robot where <condition>', a "
                   "filter on the robot objects of my mates", key_path=where,
                   hint='e.g. players: robot where robot_type == "carrier"')
        return None
    if match.group(2) is None:
        return None
    assert isinstance(text, str)
    start = len(text) - len(text.lstrip()) + match.start(2)
    return _shifted_compile(node, "any robot where ", start, match.group(2), where, ctx)


def _utility_expression(node: ScalarNode, otype: str, where: str, ctx: SelectorContext,
                        sink: Diagnostics) -> Callable[[Any, Any, Any], Any] | None:
    """A utility expression: compiled inside ``any robot where any OTYPE where
    (...)`` so that bare names are the option's and ``outer.`` the player's,
    with diagnostics placed in the utility's own text; must be a number."""
    from mapfocus.lang.conditions import DEFAULT_FUNCTIONS, DEFAULT_LIMITS, OBJECT_FIELDS
    from mapfocus.lang.conditions.checker import analyse
    from mapfocus.lang.conditions.compiler import Compiler
    from mapfocus.model.objecttypes import TypeRegistry

    text = str(node.value)
    option = ctx.types.get(otype)
    if text.strip().isidentifier() and option is not None and (
            text.strip() not in option.attributes and text.strip() not in OBJECT_FIELDS):
        # A lone word that names nothing: most likely a utility by name.
        sink.error(node.mark, "choose-utility", f"unknown utility {text.strip()!r}: 'utility' "
                   "is {closer: <point attribute of the option, or location>} or an "
                   "expression (a number)", key_path=where,
                   hint="e.g. utility: {closer: location}, or "
                        "utility: \"-dist(x, y, outer.x, outer.y)\"")
        return None
    prefix = f"any robot where any {otype} where "
    # First its type alone ("(U) == (U)" holds for any type), so that a
    # well-formed utility of the wrong type gets a message about utilities.
    problems, typed, _ = analyse(f"{prefix}({text}) == ({text})", TypeRegistry(dict(ctx.types)),
                                 DEFAULT_FUNCTIONS, {}, {}, "bool", DEFAULT_LIMITS)
    if not problems and typed is not None:
        kind = typed.children[0].children[0].children[0].type
        if kind not in ("number", "any"):
            sink.error(node.mark, "choose-utility", f"a utility is a number, but this "
                       f"expression is {'an' if kind[0] in 'aeiou' else 'a'} {kind}",
                       key_path=where, hint="e.g. utility: \"-dist(x, y, outer.x, outer.y)\" "
                                            "(bare names: the option; outer.NAME: the player)")
            return None
    # "-(U) < inf": the real compile, with the rule set's functions and located
    # diagnostics; a non-number U is an error of the unary minus.
    compiled = _shifted_compile(node, prefix + "-(", 0, text + ") < inf", where, ctx)
    tree = getattr(compiled, "tree", None)  # the typed tree of a Condition
    if tree is None:
        return None
    # any robot > any option > '<' > unary '-' > U
    return Compiler().compile(tree.children[0].children[0].children[0].children[0])


def _shifted_compile(node: ScalarNode, prefix: str, start: int, text: str, where: str,
                     ctx: SelectorContext) -> CompiledCondition | None:
    """Compile ``prefix + text`` (``text`` from character ``start`` of the scalar)
    with the origin shifted so that diagnostics land in the scalar."""
    shifted = ScalarNode(Mark(node.mark.path, node.mark.line,
                              node.mark.col - len(prefix) + start),
                         prefix + text, node.tag, node.style)
    return ctx.compile(shifted.value, shifted, where)  # type: ignore[arg-type]


def _option_filter(node: Node | None, otype: str, where: str, ctx: SelectorContext,
                   sink: Diagnostics) -> CompiledCondition | None:
    if node is None:
        return None
    if not (isinstance(node, ScalarNode) and isinstance(node.value, str)):
        sink.error(node.mark, "type", "'where' is a condition (a string)", key_path=where)
        return None
    # Compiled as "any TYPE where ...": shift the origin so columns land in the string.
    prefix = f"any {otype} where "
    shifted = ScalarNode(Mark(node.mark.path, node.mark.line, node.mark.col - len(prefix)),
                         prefix + node.value, node.tag, node.style)
    return ctx.compile(shifted.value, shifted, where)  # type: ignore[arg-type]


def _utility(node: Node | None, holder: MapNode, where: str, sink: Diagnostics,
             otype: ObjectType | None = None) -> str | None:
    """The point attribute ``{closer: ATTR}`` names, checked against the
    options' type ``otype`` (an :class:`~mapfocus.model.objecttypes.ObjectType`,
    None when unknown): a misspelt attribute, one that is not a point, or the
    location of objects located EveryWhere would give no option a utility, and
    the rule could never fire."""
    if isinstance(node, MapNode) and len(node) == 1:
        (kind, arg), = node.items()
        if kind in _UTILITIES and isinstance(getattr(arg, "value", None), str):
            name = str(arg.value)  # type: ignore[union-attr]
            if otype is None or _point_attribute(name, otype, arg, f"{where}.utility.{kind}",
                                                 sink):
                return name
            return None
    sink.error(_at(node, holder), "choose-utility",
               "'utility' is {closer: <point attribute of the option, or location>}",
               hint="utility = minus the distance from a player to that point",
               key_path=f"{where}.utility")
    return None


def _point_attribute(name: str, otype: ObjectType, at: Node, where: str, sink: Diagnostics) -> bool:
    """Whether ``name`` is ``location`` of a type placed at points, or a declared
    point attribute of ``otype``; reports why not (located at ``at``)."""
    attributes = otype.attributes
    if name == "location":
        if otype.placement != "everywhere":
            return True
        sink.error(at.mark, "choose-utility",
                   f"objects of type '{otype.name}' are located EveryWhere: no distance to "
                   "their location", hint=_point_hint(otype), key_path=where)
        return False
    spec = attributes.get(name)
    if spec is None:
        sink.error(at.mark, "unknown-attribute", f"type '{otype.name}' has no attribute '{name}'",
                   hint=did_you_mean(name, [*attributes, "location"]) or _point_hint(otype),
                   key_path=where)
        return False
    if spec.kind != "point":
        sink.error(at.mark, "choose-utility",
                   f"attribute '{name}' of type '{otype.name}' is {spec.kind}, not a point: "
                   "no distance to it", hint=_point_hint(otype), key_path=where)
        return False
    return True


def _point_hint(otype: ObjectType) -> str:
    points = [n for n, a in otype.attributes.items() if a.kind == "point"]
    if otype.placement != "everywhere":
        points.append("location")
    if not points:
        return f"type '{otype.name}' has no point attribute: declare one under " \
               f"types.{otype.name}.attributes"
    return "point attributes of '" + otype.name + "': " + ", ".join(points)


def _role(node: MapNode, name: str, where: str, ctx: SelectorContext,
          sink: Diagnostics) -> str | None:
    role_node = node.get("role")
    roles = ctx.roles.get(name)
    if roles is None:
        if role_node is not None:
            sink.error(role_node.mark, "role-on-non-cb",
                       f"'{name}' is not a cooperative behaviour: it has no roles",
                       key_path=f"{where}.role")
        return None
    role = getattr(role_node, "value", None)
    if role_node is None:
        sink.error(node.mark, "missing-role", f"CB '{name}' is run in a role: add "
                   f"'role: <{'|'.join(roles)}>'", key_path=f"{where}.role")
        return None
    if role not in roles:
        # The roles are listed even with a did-you-mean: the author sees them all.
        guess = did_you_mean(str(role), roles)
        listed = "its roles: " + ", ".join(roles)
        sink.error(role_node.mark, "unknown-role", f"CB '{name}' has no role {role!r}",
                   hint=f"{guess} ({listed})" if guess else listed, key_path=f"{where}.role")
        return None
    return str(role)


def _transition(node: Node, where: str, names: list[str], ctx: SelectorContext,
                guards: dict[str, Guard | None], sink: Diagnostics) -> Transition | None:
    if not isinstance(node, MapNode):
        sink.error(node.mark, "type", "a transition is a mapping {when, to}", key_path=where)
        return None
    check_keys(node, TRANSITION, sink, where)
    to = node.get("to")
    target = getattr(to, "value", None)
    if to is None or target not in names:
        sink.error(_at(to, node), "unknown-state" if to is not None else "missing-key",
                   f"unknown state {target!r}" if to is not None
                   else "a transition needs 'to: <state>'",
                   hint=did_you_mean(str(target), names) if to is not None else None,
                   key_path=f"{where}.to")
        return None
    if node.get("when") is None:
        sink.error(node.mark, "missing-key", "a transition needs 'when'", key_path=f"{where}.when")
        return None
    when = _guard(node.get("when"), f"{where}.when", ctx, guards, sink)
    return None if when is None else Transition(when, str(target), node.mark)


def _check_graph(spec: SelectorSpec, sink: Diagnostics) -> None:
    g = spec.graph()
    reachable = nx.descendants(g, spec.initial) | {spec.initial}
    for s in spec.states.values():
        where = f"selector.states.{s.name}"
        if s.name not in reachable:
            sink.error(s.mark, "unreachable-state",
                       f"state '{s.name}' cannot be reached from '{spec.initial}'",
                       key_path=where)
        elif not s.final and len(spec.states) > 1 and not any(
                t.to != s.name for t in s.transitions):
            sink.error(s.mark, "dead-end-state",
                       f"state '{s.name}' cannot be left: add a transition, or 'final: true'",
                       key_path=where)


def _at(node: Node | None, fallback: Node) -> Mark:
    """Where to report: ``node`` when it exists (even an empty mapping), else ``fallback``."""
    return fallback.mark if node is None else node.mark


# 0.1 called the automaton ``Selector``, the name of py_trees' composite.
__getattr__ = deprecated_names(__name__, {"Selector": "SelectorFSA"}, globals())
