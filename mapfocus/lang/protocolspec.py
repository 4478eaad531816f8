"""Declarative protocols: how robots coordinate, as state machines in YAML.

A cooperative behaviour (CB) is run by two or more robots that "agree by
explicit messages" (section 3.4 of the paper). *How* they agree is a
**protocol**, declared under ``protocols:`` in a behaviour file: for each
role, states, and transitions triggered by a received message (with a
guard over its fields), a timer, a condition or an input from the behaviour
tree, with actions (send, set, open or join a conversation, award) on the
way. The shipped recruitment handshake is one (``behaviours/recruit.yaml``);
:mod:`mapfocus.robot.protocols` runs them.

::

    protocols:
      claim:
        conversation: claim          # the field naming the conversation: "<initiator>/<n>"
        params: {patience: 2.0}      # times, overridden by the CB's `protocol: with:`
        roles:
          claimer:
            initial: free
            states:
              free:
                transitions:
                  - input: claim                        # from the tree (protocol_input)
                    do: [open, {send: {message: claim, to: broadcast,
                                       fields: {sector: var.sector}}}]
                    goto: claiming
              claiming:
                transitions:
                  - message: claim                      # someone else claims it too
                    conversation: any
                    when: "msg.sector == var.sector and msg.sender != me.id"
                    goto: free
                  - after: $patience
                    goto: owner
              owner: {transitions: [{input: release, goto: free}]}

Conversations
    Every message of a protocol carries its ``conversation`` field, filled
    in by the protocol (never written in ``fields:``): a role that ``open``\\s
    a conversation gets a new id ``"<robot>/<n>"`` (``n`` counts from 1 and
    only grows), one that ``join``\\s takes the id of the message (or offer)
    it answers and its sender becomes its **peer**. A message transition
    only sees messages of the role's current conversation unless it says
    ``conversation: any`` (or ``newer``: a conversation of the sender newer
    than the last one this role joined from it). A role entering its
    ``initial`` state forgets its conversation and peer. Every message of
    the current conversation from the peer is news of it, except the offer
    that opened it (see ``silence``).

Transitions (``transitions:`` of a state, then the role's ``any:``; the first that matches fires)
    =============  ============================================================
    trigger        fires
    =============  ============================================================
    ``input: N``   when the tree delivers input N (``protocol_input``,
                   ``protocol_answer``, ...); a role with ``offers`` gets the
                   chosen offer as ``msg`` (with ``msg.bid``)
    ``message: K`` when a message of kind K (or a list) arrives for me;
                   ``from: peer|other|any``, ``conversation: current|newer|any``,
                   ``to_me: true`` (addressed to me, not broadcast),
                   ``once: true`` (once per sender and conversation; robots
                   this role already sent a message to count as done)
    ``after: T``   T seconds after entering the state
    ``silence: T`` when the peer has not been heard for more than T seconds
    ``every: T``   every T seconds in the state (``first: T0`` after entering)
    ``when: E``    alone: when condition E holds (at each step); beside
                   another trigger: its guard
    =============  ============================================================

    Times are numbers or ``$param``. A robot's machines take in what is new
    and apply their timers whenever a leaf that drives the protocol ticks --
    or, for a protocol declared ``always: true``, at every tick of the robot,
    whatever behaviour runs (a sector's owner must answer claims while it
    carries an item). Messages are taken in as they arrive;
    of the timed triggers (after, silence, every, a lone when) at most one
    fires per step, the first in order. ``goto: S`` enters S (again, when it
    is the current state: its timers restart); without ``goto`` the role
    stays where it is.

Actions (``do:``, in order)
    ``open``, ``join``, ``leave`` (forget the conversation and the peer);
    ``send: {message, to, fields, conversation}`` -- ``to`` is ``peer``
    (the default), ``sender``, ``broadcast``, ``bidders`` or an id
    expression, ``conversation: message`` answers in the received message's
    conversation; ``set: {VAR: EXPR}``; ``award: {winner, others, fields}``
    sends ``winner`` to the best bid (highest value, then lowest robot id),
    ``others`` to the other bidders, and makes the winner the peer (a
    transition that awards fires only when there is a bid).

States
    ``partner: true`` -- while here, the peer is the robot's partner
    (``me.partner``, what ``approach_peer`` and ``follow_peer`` go
    to); ``aborts: true`` -- the CB running this role fails when it gets
    here; ``bids: {accept: K, refuse: K, value: FIELD}`` -- here, the
    current conversation's accept and refuse messages are collected as bids
    (the first answer of each sender counts) and go no further.

Roles
    ``offers: {message: K, keep: T}`` keeps, per sender, its newest message
    of kind K heard less than T seconds ago and newer than any conversation
    joined from it: what ``protocol_answer`` answers (the offer the
    Selector's ``choose:`` game chose among its own options, or the one the
    game among the mates in view gives me). ``bid: EXPR`` says how well I fit an offer
    (``msg`` is the offer); ``protocol_answer`` passes it as ``msg.bid``.

Checks (``mapfocus validate``): unknown states, messages, fields, roles and
parameters; every field of a sent message given, with its type; and the
obvious deadlocks: a state other than the initial one with no way out
(``protocol-no-exit``), a message waited for that no role of any protocol
and no ``send`` action of a behaviour sends (``protocol-never-sent``); a
partner state without ``silence:`` waits forever for a lost mate (a warning,
``protocol-no-silence``).

>>> from mapfocus.lang.yamlsource import load_yaml_text
>>> sink = Diagnostics()
>>> root = load_yaml_text('''
... ping:
...   conversation: call
...   roles:
...     asker:
...       initial: idle
...       states:
...         idle: {transitions: [{input: ask, do: [open], goto: askng}]}
... ''')
>>> found: dict[str, ProtocolDef] = {}
>>> parse_protocols(root, "p.yaml", found, sink)
>>> sorted(found), [d.format() for d in sink.items]  # doctest: +NORMALIZE_WHITESPACE
(['ping'], [])
>>> check_structure(found["ping"], sink)
>>> print(sink.items[0].format())  # doctest: +NORMALIZE_WHITESPACE
<string>:8:61: error[protocol-unknown-state]: unknown state 'askng'
    (at protocols.ping.roles.asker.states.idle.transitions[0].goto); states: idle
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Final, Literal, TypeAlias, TypeVar

from mapfocus.diagnostics import Diagnostics, Mark, did_you_mean
from mapfocus.lang.conditions import compile_condition
from mapfocus.lang.conditions.functions import FunctionRegistry
from mapfocus.lang.conditions.vocabulary import kind_type, lenient
from mapfocus.lang.exprparams import accepted_types
from mapfocus.lang.schema import (
    INVALID,
    Bool,
    Field,
    Float,
    List,
    Map,
    MapOf,
    Null,
    OneOf,
    Str,
    check_keys,
)
from mapfocus.lang.yamlsource import MapNode, Node, ScalarNode, SeqNode
from mapfocus.model.objecttypes import MessageType, TypeRegistry

__all__ = [
    "ACTION_WORDS", "MESSAGE_BUILTINS", "PROTOCOL", "RECIPIENT_WORDS", "TIMED_TRIGGERS",
    "TRIGGERS", "Award",
    "Bids", "ConversationStep", "Expr", "Offers", "ProtocolDef", "RoleSpec", "Send", "SetVars",
    "StateDef", "Transition", "all_transitions", "check_never_sent", "check_semantics",
    "check_structure", "parse_protocols",
]

Trigger: TypeAlias = Literal["input", "message", "after", "silence", "every", "when"]
#: The keys that make a transition fire, in the order they are looked for.
TRIGGERS: Final[tuple[Trigger, ...]] = ("input", "message", "after", "silence", "every",
                                        "when")
#: The triggers checked at each step (at most one of them fires per step).
TIMED_TRIGGERS: Final = frozenset({"after", "silence", "every", "when"})
#: Who a ``send`` goes to, besides an id expression.
RECIPIENT_WORDS: Final = ("peer", "sender", "broadcast", "bidders")
#: The actions written as one word.
ACTION_WORDS: Final = ("open", "join", "leave")
Sender: TypeAlias = Literal["any", "peer", "other"]
Scope: TypeAlias = Literal["current", "newer", "any"]

# -- the grammar, declared once (keys and JSON Schema) --------------------------------------
_TIME = OneOf(Float(min=0), Str(), doc="seconds, or $param")
_EXPR = OneOf(Str(), Float(), Bool(), doc="an expression of the condition language")
SEND = Map({
    "message": Field(Str(), required=True, doc="the message kind (declared under messages:)"),
    "to": Field(Str(), default="peer",
                doc="peer, sender, broadcast, bidders, or an id expression"),
    "fields": Field(MapOf(_EXPR), default={}, doc="field -> expression"),
    "conversation": Field(Str(enum=["current", "message"]), default="current",
                          doc="current, or the received message's (a reply)"),
}, name="send")
AWARD = Map({
    "winner": Field(Str(), required=True, doc="the message kind sent to the best bid"),
    "others": Field(Str(), doc="the message kind sent to the other bidders"),
    "fields": Field(MapOf(_EXPR), default={}, doc="fields of the winner's message"),
}, name="award")
_ACTION = OneOf(Str(enum=list(ACTION_WORDS)),
                Map({"send": Field(SEND)}, name="send action"),
                Map({"set": Field(MapOf(_EXPR))}, name="set action"),
                Map({"award": Field(AWARD)}, name="award action"),
                doc="open, join, leave, {send: ...}, {set: ...} or {award: ...}")
TRANSITION = Map({
    "doc": Field(Str(), default=""),
    "input": Field(Str(), doc="an input the behaviour tree delivers"),
    "message": Field(OneOf(Str(), List(Str())), doc="a received message kind (or a list)"),
    "after": Field(_TIME, doc="seconds after entering the state"),
    "silence": Field(_TIME, doc="seconds without news of the peer"),
    "every": Field(_TIME, doc="a period, while in the state"),
    "first": Field(_TIME, doc="with every: the first firing after entering"),
    "when": Field(_EXPR, doc="a condition (alone: the trigger; else the guard)"),
    "from": Field(Str(enum=["any", "peer", "other"]), default="any"),
    "conversation": Field(Str(enum=["current", "newer", "any"]), default="current"),
    "to_me": Field(Bool(), default=False, doc="only messages addressed to me"),
    "once": Field(Bool(), default=False, doc="once per sender and conversation"),
    "do": Field(List(_ACTION), default=[]),
    "goto": Field(Str(), doc="the next state (none: stay)"),
}, name="transition")
BIDS = Map({
    "accept": Field(Str(), required=True, doc="the message kind of a bid"),
    "refuse": Field(Str(), doc="the message kind of a refusal"),
    "value": Field(Str(), required=True, doc="the bid's field that ranks it"),
}, name="bids")
STATE = Map({
    "doc": Field(Str(), default=""),
    "partner": Field(Bool(), default=False, doc="the peer is my partner here"),
    "aborts": Field(Bool(), default=False, doc="the CB running this role fails here"),
    "bids": Field(BIDS),
    "transitions": Field(List(TRANSITION), default=[]),
}, name="state")
OFFERS = Map({
    "message": Field(Str(), required=True, doc="the message kind offered"),
    "keep": Field(_TIME, required=True, doc="how long an offer stays open"),
}, name="offers")
ROLE = Map({
    "doc": Field(Str(), default=""),
    "initial": Field(Str(), required=True),
    "offers": Field(OFFERS),
    "bid": Field(_EXPR, doc="how well I fit an offer (msg is the offer)"),
    # `done:` (nothing) is a state with nothing to do, as the parser reads it (_state)
    "states": Field(MapOf(OneOf(STATE, Null, doc="a state (nothing: no transitions)"),
                          min_len=1), required=True),
    "any": Field(List(TRANSITION), default=[], doc="transitions tried in every state"),
}, name="protocol role")
#: A protocol's declaration (also rendered as JSON Schema by :mod:`mapfocus.lang.jsonschemas`).
PROTOCOL: Final = Map({
    "doc": Field(Str(), default=""),
    "conversation": Field(Str(), required=True, doc="the field naming the conversation"),
    "params": Field(MapOf(Float(min=0)), default={}, doc="times (s), by name"),
    "always": Field(Bool(), default=False,
                    doc="run at every tick, whatever behaviour runs (default: while a "
                        "leaf that drives it is ticked)"),
    "roles": Field(MapOf(ROLE, min_len=1), required=True),
}, name="protocol")


# -- what a protocol is, once parsed -------------------------------------------------------
@dataclass
class Expr:
    """An expression of the condition language written at ``node``; ``compiled``
    is filled by the semantic check (None until then, or if it failed)."""

    node: ScalarNode
    where: str
    compiled: Any = None

    @property
    def text(self) -> str:
        return str(self.node.value)


@dataclass
class Send:
    message: str
    to: str | Expr
    fields: dict[str, Expr]
    reply: bool
    mark: Mark
    where: str


@dataclass
class SetVars:
    values: dict[str, Expr]
    mark: Mark
    where: str


@dataclass
class Award:
    winner: str
    others: str | None
    fields: dict[str, Expr]
    mark: Mark
    where: str


@dataclass
class ConversationStep:
    step: Literal["open", "join", "leave"]
    mark: Mark
    where: str


Action: TypeAlias = Send | SetVars | Award | ConversationStep
Time: TypeAlias = float | str  # seconds, or the name of a parameter


@dataclass
class Transition:
    """One transition: its trigger, options, guard, actions and target."""

    trigger: Trigger
    mark: Mark
    where: str
    name: str | None = None                # input
    kinds: tuple[str, ...] = ()            # message
    time: Time | None = None               # after, silence, every
    first: Time | None = None              # every
    time_mark: Mark | None = None          # where ``time`` is written
    first_mark: Mark | None = None         # where ``first`` is written
    guard: Expr | None = None
    sender: Sender = "any"
    scope: Scope = "current"
    to_me: bool = False
    once: bool = False
    actions: tuple[Action, ...] = ()
    goto: str | None = None
    goto_mark: Mark | None = None

    @property
    def awards(self) -> bool:
        return any(isinstance(a, Award) for a in self.actions)


@dataclass
class Bids:
    accept: str
    refuse: str | None
    value: str
    mark: Mark


@dataclass
class StateDef:
    name: str
    mark: Mark
    partner: bool = False
    aborts: bool = False
    bids: Bids | None = None
    on: list[Transition] = field(default_factory=list)


@dataclass
class Offers:
    message: str
    keep: Time
    mark: Mark


@dataclass
class RoleSpec:
    name: str
    mark: Mark
    initial: str
    initial_mark: Mark
    states: dict[str, StateDef]
    any: list[Transition] = field(default_factory=list)
    offers: Offers | None = None
    bid: Expr | None = None


@dataclass
class ProtocolDef:
    """A protocol as a file declares it (:func:`parse_protocols`)."""

    name: str
    path: str
    mark: Mark
    conversation: str
    params: dict[str, float]
    roles: dict[str, RoleSpec]
    doc: str = ""
    #: Run at every tick of the robot, not only while a leaf that drives it ticks.
    always: bool = False
    #: The fields of every message kind it names, by kind (filled by the check).
    message_fields: dict[str, tuple[str, ...]] = field(default_factory=dict)
    #: Their kinds, by message kind then field (filled by the check).
    field_kinds: dict[str, dict[str, str]] = field(default_factory=dict)

    def transitions(self) -> Iterator[tuple[RoleSpec, StateDef | None, Transition]]:
        """Every transition with its role and state (None: the role's ``any``)."""
        for role in self.roles.values():
            for state in role.states.values():
                for t in state.on:
                    yield role, state, t
            for t in role.any:
                yield role, None, t

    def expressions(self) -> Iterator[Expr]:
        for role in self.roles.values():
            if role.bid is not None:
                yield role.bid
        for _role, _state, t in self.transitions():
            if t.guard is not None:
                yield t.guard
            for a in t.actions:
                yield from _action_exprs(a)


def all_transitions(p: ProtocolDef) -> list[Transition]:
    return [t for _r, _s, t in p.transitions()]


def _action_exprs(a: Action) -> Iterable[Expr]:
    if isinstance(a, Send):
        if isinstance(a.to, Expr):
            yield a.to
        yield from a.fields.values()
    elif isinstance(a, SetVars):
        yield from a.values.values()
    elif isinstance(a, Award):
        yield from a.fields.values()


# -- parsing ---------------------------------------------------------------------------------
def parse_protocols(node: Node | None, path: str, into: dict[str, ProtocolDef],
                    sink: Diagnostics) -> None:
    """Read a ``protocols:`` section (name -> protocol) into ``into``, reporting
    every shape error at once (the semantic checks come later, with the types)."""
    if node is None:
        return
    if not isinstance(node, MapNode):
        sink.error(node.mark, "type", "'protocols' is a mapping of protocol names",
                   key_path="protocols")
        return
    for name, body in node.items():
        key = node.key_node(name)
        mark = key.mark if key else node.mark
        where = f"protocols.{name}"
        if name in into:
            sink.error(mark, "duplicate-protocol",
                       f"protocol '{name}' is already declared at {into[name].mark}",
                       key_path=where)
            continue
        parsed = _protocol(name, body, path, mark, where, sink)
        if parsed is not None:
            into[name] = parsed


def _protocol(name: str, body: Node, path: str, mark: Mark, where: str,
              sink: Diagnostics) -> ProtocolDef | None:
    if not isinstance(body, MapNode):
        sink.error(body.mark, "type", f"protocol '{name}' is a mapping", key_path=where)
        return None
    check_keys(body, PROTOCOL, sink, where)
    conv = _required_word(body, "conversation", f"protocol '{name}' needs 'conversation: "
                          "FIELD' (the field every message of it carries)", where, sink)
    params: dict[str, float] = {}
    pnode = body.get("params")
    if pnode is not None:
        checked = PROTOCOL.fields["params"].schema.check(pnode, sink, f"{where}.params")
        if isinstance(checked, dict):
            params = {k: float(v) for k, v in checked.items() if isinstance(v, int | float)}
        if isinstance(pnode, MapNode):
            # declared, if badly: its value has its own error, and `$name` or a CB's
            # `with: {name: ...}` naming it is no second mistake
            params.update({k: 0.0 for k, _v in pnode.items() if k not in params})
    roles = _entries(body, "roles", f"protocol '{name}' needs 'roles:' (role name -> states)",
                     _role, where, sink)
    doc = body.get("doc")
    return ProtocolDef(name, path, mark, conv or "", params, roles,
                       str(doc.value) if isinstance(doc, ScalarNode) else "",
                       always=_flag(body, "always", where, sink))


_T = TypeVar("_T")


def _entries(body: MapNode, key: str, missing: str,
             parse: Callable[[str, Node, Mark, str, Diagnostics], _T | None], where: str,
             sink: Diagnostics) -> dict[str, _T]:
    """The named entries of ``body[key]`` (roles, states), each parsed by ``parse``;
    ``missing`` is the error when there is none."""
    node = body.get(key)
    out: dict[str, _T] = {}
    if not isinstance(node, MapNode) or len(node) == 0:
        sink.error(_at(node, body), "missing-key" if node is None else "type", missing,
                   key_path=f"{where}.{key}")
        return out
    for name, value in node.items():
        kn = node.key_node(name)
        parsed = parse(name, value, kn.mark if kn else node.mark, f"{where}.{key}.{name}", sink)
        if parsed is not None:
            out[name] = parsed
    return out


def _role(name: str, body: Node, mark: Mark, where: str, sink: Diagnostics) -> RoleSpec | None:
    if not isinstance(body, MapNode):
        sink.error(body.mark, "type", f"role '{name}' is a mapping", key_path=where)
        return None
    check_keys(body, ROLE, sink, where)
    init_node = body.get("initial")
    initial = _required_word(body, "initial", f"role '{name}' needs 'initial: STATE'", where,
                             sink)
    states = _entries(body, "states", f"role '{name}' needs 'states:' (state name -> "
                      "transitions)", _state, where, sink)
    role = RoleSpec(name, mark, initial or "", _at(init_node, body), states,
                    _transitions(body.get("any"), f"{where}.any", sink))
    onode = body.get("offers")
    if isinstance(onode, MapNode):
        check_keys(onode, OFFERS, sink, f"{where}.offers")
        kind = _word(onode.get("message"), f"{where}.offers.message", sink)
        keep = _time(onode.get("keep"), f"{where}.offers.keep", sink)
        if onode.get("message") is None or onode.get("keep") is None:
            sink.error(onode.mark, "missing-key", "offers need 'message' and 'keep'",
                       key_path=f"{where}.offers")
        elif kind is not None and keep is not None:
            role.offers = Offers(kind, keep, onode.mark)
    elif onode is not None:
        sink.error(onode.mark, "type", "'offers' is a mapping {message, keep}",
                   key_path=f"{where}.offers")
    role.bid = _expr(body.get("bid"), f"{where}.bid", sink)
    return role


def _state(name: str, body: Node, mark: Mark, where: str, sink: Diagnostics) -> StateDef | None:
    if isinstance(body, ScalarNode) and body.value is None:
        return StateDef(name, mark)  # `done:` -- a state with nothing to do
    if not isinstance(body, MapNode):
        sink.error(body.mark, "type", f"state '{name}' is a mapping", key_path=where)
        return None
    check_keys(body, STATE, sink, where)
    st = StateDef(name, mark, _flag(body, "partner", where, sink),
                  _flag(body, "aborts", where, sink),
                  on=_transitions(body.get("transitions"), f"{where}.transitions", sink))
    bnode = body.get("bids")
    if bnode is not None:
        checked = BIDS.check(bnode, sink, f"{where}.bids")
        if isinstance(checked, dict) and isinstance(checked.get("accept"), str) \
                and isinstance(checked.get("value"), str):
            refuse = checked.get("refuse")
            st.bids = Bids(checked["accept"], refuse if isinstance(refuse, str) else None,
                           checked["value"], bnode.mark)
    return st


def _transitions(node: Node | None, where: str, sink: Diagnostics) -> list[Transition]:
    if node is None:
        return []
    if not isinstance(node, SeqNode):
        sink.error(node.mark, "type", "expected a list of transitions", key_path=where)
        return []
    out = []
    for i, item in enumerate(node.items):
        t = _transition(item, f"{where}[{i}]", sink)
        if t is not None:
            out.append(t)
    return out


def _transition(node: Node, where: str, sink: Diagnostics) -> Transition | None:
    if not isinstance(node, MapNode):
        sink.error(node.mark, "type", "a transition is a mapping (e.g. {message: K, goto: S})",
                   key_path=where)
        return None
    check_keys(node, TRANSITION, sink, where)
    found = [k for k in TRIGGERS[:-1] if node.get(k) is not None]
    if not found and node.get("when") is None:
        sink.error(node.mark, "protocol-no-trigger",
                   "a transition needs a trigger: input, message, after, silence, every or when",
                   key_path=where)
        return None
    if len(found) > 1:
        sink.error(node.mark, "protocol-triggers",
                   f"a transition has one trigger; this one has {', '.join(found)}",
                   hint="split it into one transition per trigger", key_path=where)
        return None
    trigger: Trigger = found[0] if found else "when"
    t = Transition(trigger, node.mark, where)
    value = node.get(trigger) if trigger != "when" else None
    if trigger == "input":
        t.name = _word(value, f"{where}.input", sink)
    elif trigger == "message":
        t.kinds = _kinds(value, f"{where}.message", sink)
    elif value is not None:
        t.time, t.time_mark = _time(value, f"{where}.{trigger}", sink), value.mark
    first = node.get("first")
    if first is not None:
        if trigger != "every":
            sink.error(first.mark, "protocol-option", "'first' goes with 'every' only",
                       key_path=f"{where}.first")
        t.first, t.first_mark = _time(first, f"{where}.first", sink), first.mark
    t.guard = _expr(node.get("when"), f"{where}.when", sink)
    _message_options(t, node, where, sink)
    t.actions = tuple(_actions(node.get("do"), f"{where}.do", sink))
    goto = node.get("goto")
    if goto is not None:
        t.goto, t.goto_mark = _word(goto, f"{where}.goto", sink), goto.mark
    return t


def _message_options(t: Transition, node: MapNode, where: str, sink: Diagnostics) -> None:
    for key in ("from", "conversation", "to_me", "once"):
        value = node.get(key)
        if value is None:
            continue
        if t.trigger != "message":
            sink.error(value.mark, "protocol-option", f"'{key}' goes with 'message' only",
                       key_path=f"{where}.{key}")
            continue
        checked = TRANSITION.fields[key].schema.check(value, sink, f"{where}.{key}")
        if checked is INVALID or checked is None:
            continue
        if key == "from":
            t.sender = checked
        elif key == "conversation":
            t.scope = checked
        elif key == "to_me":
            t.to_me = bool(checked)
        else:
            t.once = bool(checked)


def _actions(node: Node | None, where: str, sink: Diagnostics) -> Iterable[Action]:
    if node is None:
        return
    if not isinstance(node, SeqNode):
        sink.error(node.mark, "type", "'do' is a list of actions", key_path=where)
        return
    for i, item in enumerate(node.items):
        at = f"{where}[{i}]"
        if isinstance(item, ScalarNode) and item.value in ACTION_WORDS:
            yield ConversationStep(item.value, item.mark, at)  # type: ignore[arg-type]
            continue
        if not isinstance(item, MapNode) or len(item) != 1:
            sink.error(item.mark, "protocol-action",
                       "an action is open, join, leave, {send: ...}, {set: ...} or {award: ...}",
                       hint=did_you_mean(str(getattr(item, "value", "")), ACTION_WORDS),
                       key_path=at)
            continue
        (key, body), = item.items()
        kn = item.key_node(key)
        mark = kn.mark if kn else item.mark
        action: Action | None
        if key == "send":
            action = _send(body, mark, f"{at}.send", sink)
        elif key == "set":
            action = _set(body, mark, f"{at}.set", sink)
        elif key == "award":
            action = _award(body, mark, f"{at}.award", sink)
        else:
            sink.error(mark, "protocol-action", f"unknown action '{key}'",
                       hint=did_you_mean(key, ("send", "set", "award", *ACTION_WORDS))
                       or "actions: open, join, leave, send, set, award", key_path=f"{at}.{key}")
            continue
        if action is not None:
            yield action


def _send(body: Node, mark: Mark, where: str, sink: Diagnostics) -> Send | None:
    if not isinstance(body, MapNode):
        sink.error(body.mark, "type", "'send' is a mapping {message, to, fields}",
                   key_path=where)
        return None
    check_keys(body, SEND, sink, where)
    kind = _required_word(body, "message", "say which message to send: 'message: KIND'", where,
                          sink)
    to_node = body.get("to")
    to: str | Expr = "peer"
    if isinstance(to_node, ScalarNode) and to_node.value in RECIPIENT_WORDS:
        to = str(to_node.value)
    elif to_node is not None:
        e = _expr(to_node, f"{where}.to", sink)
        if e is not None:
            to = e
    conv = body.get("conversation")
    reply = False
    if conv is not None:
        checked = SEND.fields["conversation"].schema.check(conv, sink, f"{where}.conversation")
        reply = checked == "message"
    fields = _fields(body.get("fields"), f"{where}.fields", sink)
    if kind is None:
        return None
    return Send(kind, to, fields, reply, mark, where)


def _set(body: Node, mark: Mark, where: str, sink: Diagnostics) -> SetVars | None:
    if not isinstance(body, MapNode) or len(body) == 0:
        sink.error(body.mark, "type", "'set' maps variables to expressions", key_path=where)
        return None
    return SetVars(_fields(body, where, sink), mark, where)


def _award(body: Node, mark: Mark, where: str, sink: Diagnostics) -> Award | None:
    if not isinstance(body, MapNode):
        sink.error(body.mark, "type", "'award' is a mapping {winner, others, fields}",
                   key_path=where)
        return None
    check_keys(body, AWARD, sink, where)
    winner = _required_word(body, "winner", "say what the best bid gets: 'winner: KIND'", where,
                            sink)
    others = _word(body.get("others"), f"{where}.others", sink)
    fields = _fields(body.get("fields"), f"{where}.fields", sink)
    return None if winner is None else Award(winner, others, fields, mark, where)


def _fields(node: Node | None, where: str, sink: Diagnostics) -> dict[str, Expr]:
    if node is None:
        return {}
    if not isinstance(node, MapNode):
        sink.error(node.mark, "type", "expected a mapping of names to expressions",
                   key_path=where)
        return {}
    out = {}
    for name, value in node.items():
        e = _expr(value, f"{where}.{name}", sink)
        if e is not None:
            out[name] = e
    return out


# -- small readers ---------------------------------------------------------------------------
def _word(node: Node | None, where: str, sink: Diagnostics) -> str | None:
    if node is None:
        return None
    if isinstance(node, ScalarNode) and isinstance(node.value, str) and node.value:
        return node.value
    sink.error(node.mark, "type", f"expected a name, got {_describe(node)}", key_path=where)
    return None


def _required_word(body: MapNode, key: str, missing: str, where: str,
                   sink: Diagnostics) -> str | None:
    """The name under ``key``; ``missing`` (a ``missing-key`` error at ``body``)
    when there is none."""
    if body.get(key) is None:
        sink.error(body.mark, "missing-key", missing, key_path=f"{where}.{key}")
        return None
    return _word(body.get(key), f"{where}.{key}", sink)


def _kinds(node: Node | None, where: str, sink: Diagnostics) -> tuple[str, ...]:
    if isinstance(node, SeqNode):
        if not node.items:
            sink.error(node.mark, "type", "expected a message kind or a list of them, got "
                       "an empty list: the transition would never fire", key_path=where)
        words = [_word(item, f"{where}[{i}]", sink) for i, item in enumerate(node.items)]
        return tuple(w for w in words if w is not None)
    word = _word(node, where, sink)
    return () if word is None else (word,)


def _time(node: Node | None, where: str, sink: Diagnostics) -> Time | None:
    if node is None:
        return None
    if isinstance(node, ScalarNode):
        v = node.value
        if isinstance(v, int | float) and not isinstance(v, bool) and v >= 0 and v == v \
                and v != float("inf"):
            return float(v)
        if isinstance(v, str) and v.startswith("$") and v[1:].isidentifier():
            return v[1:]
    sink.error(node.mark, "protocol-time",
               f"expected seconds (a number >= 0) or $param, got {_describe(node)}",
               key_path=where)
    return None


def _expr(node: Node | None, where: str, sink: Diagnostics) -> Expr | None:
    if node is None:
        return None
    if isinstance(node, ScalarNode) and isinstance(node.value, str | int | float) \
            and not isinstance(node.value, bool):
        if not isinstance(node.value, str):  # a plain number: its text is the expression
            node = ScalarNode(node.mark, repr(node.value))
        return Expr(node, where)
    if isinstance(node, ScalarNode) and isinstance(node.value, bool):
        return Expr(ScalarNode(node.mark, "true" if node.value else "false"), where)
    sink.error(node.mark, "type", f"expected an expression (a string), got {_describe(node)}",
               key_path=where)
    return None


def _flag(body: MapNode, key: str, where: str, sink: Diagnostics) -> bool:
    node = body.get(key)
    if node is None:
        return False
    if isinstance(node, ScalarNode) and isinstance(node.value, bool):
        return node.value
    sink.error(node.mark, "type", f"'{key}' is true or false, got {_describe(node)}",
               key_path=f"{where}.{key}")
    return False


def _describe(node: Node) -> str:
    if isinstance(node, MapNode):
        return "a mapping"
    if isinstance(node, SeqNode):
        return "a list"
    value = node.value if isinstance(node, ScalarNode) else None
    return "nothing" if value is None else f"{type(value).__name__} {value!r}"


def _at(node: Node | None, fallback: Node) -> Mark:
    return node.mark if node is not None else fallback.mark


# -- structure: states, targets, deadlocks ---------------------------------------------------
def check_structure(p: ProtocolDef, sink: Diagnostics) -> None:
    """What needs the whole protocol but no types: known states and params,
    a way out of every state, awards where bids are, msg-free timers."""
    for role in p.roles.values():
        where = f"protocols.{p.name}.roles.{role.name}"
        if role.initial and role.initial not in role.states:
            sink.error(role.initial_mark, "protocol-unknown-state",
                       f"unknown initial state '{role.initial}'",
                       hint=did_you_mean(role.initial, role.states)
                       or f"states: {', '.join(role.states)}", key_path=f"{where}.initial")
        for state, t in [(s, t) for s in role.states.values() for t in s.on] + \
                [(None, t) for t in role.any]:
            _check_transition(p, role, state, t, sink)
        _check_exits(p, role, sink)
        if role.bid is not None and role.offers is None:
            sink.error(role.bid.node.mark, "protocol-option",
                       "'bid' ranks offers: declare 'offers:' too", key_path=f"{where}.bid")


def _check_transition(p: ProtocolDef, role: RoleSpec, state: StateDef | None, t: Transition,
                      sink: Diagnostics) -> None:
    if t.goto is not None and t.goto not in role.states:
        sink.error(t.goto_mark or t.mark, "protocol-unknown-state",
                   f"unknown state '{t.goto}'", hint=did_you_mean(t.goto, role.states)
                   or f"states: {', '.join(role.states)}", key_path=f"{t.where}.goto")
    for time, mark, key in ((t.time, t.time_mark, t.trigger), (t.first, t.first_mark, "first")):
        if isinstance(time, str) and time not in p.params:
            # at the `$name` itself: a transition may hold two times (every, first)
            sink.error(mark or t.mark, "protocol-unknown-param", f"unknown parameter '${time}'",
                       hint=did_you_mean(time, p.params) or (
                           f"parameters: {', '.join(p.params)}" if p.params
                           else "declare it under the protocol's 'params:'"),
                       key_path=f"{t.where}.{key}")
    if t.awards and (state is None or state.bids is None):
        award = next(a for a in t.actions if isinstance(a, Award))
        sink.error(award.mark, "protocol-award", "'award' needs a state that collects 'bids:'",
                   key_path=award.where)
    for a in t.actions:
        if isinstance(a, ConversationStep) and a.step == "join" and t.trigger not in (
                "input", "message"):
            sink.error(a.mark, "protocol-action",
                       "'join' answers a message or an offer: only on message or input",
                       key_path=a.where)
        if isinstance(a, Send) and a.to == "sender" and t.trigger not in ("input", "message"):
            sink.error(a.mark, "protocol-action",
                       "'to: sender' answers a received message: only on message or input",
                       key_path=f"{a.where}.to")
        if isinstance(a, Send) and a.to == "bidders" and (state is None or state.bids is None):
            sink.error(a.mark, "protocol-action", "'to: bidders' needs a state with 'bids:'",
                       key_path=f"{a.where}.to")
    if t.trigger == "silence" and state is not None and not _has_peer_source(role):
        sink.error(t.mark, "protocol-option",
                   "'silence' waits for news of a peer, and this role never has one "
                   "(no join, no award)", key_path=t.where)


def _has_peer_source(role: RoleSpec) -> bool:
    ts = [t for s in role.states.values() for t in s.on] + role.any
    return any(isinstance(a, Award) or (isinstance(a, ConversationStep) and a.step == "join")
               for t in ts for a in t.actions)


def _check_exits(p: ProtocolDef, role: RoleSpec, sink: Diagnostics) -> None:
    """Every state but the initial one needs a way out; a partner state
    without silence only warns (its peer may never be lost)."""
    any_out = {t.goto for t in role.any if t.goto is not None}
    # With an unknown (or unreadable) initial state, which state may be a dead end
    # is unknown: its own error says so, and a no-exit here would be a false alarm.
    known_initial = role.initial in role.states
    for s in role.states.values():
        where = f"protocols.{p.name}.roles.{role.name}.states.{s.name}"
        outs = {t.goto for t in s.on if t.goto is not None} | any_out
        if known_initial and s.name != role.initial and not (outs - {s.name}):
            sink.error(s.mark, "protocol-no-exit",
                       f"state '{s.name}' has no way out: a role that gets here stays forever",
                       hint="add a transition with 'goto:' (a timeout, 'after: T', is the "
                            "safest)", key_path=where)
        if s.partner and not any(t.trigger == "silence" for t in [*s.on, *role.any]):
            sink.warning(s.mark, "protocol-no-silence",
                         f"partner state '{s.name}' has no 'silence:' transition: a lost "
                         "partner keeps the role here forever", key_path=where)


def check_never_sent(protocols: Mapping[str, ProtocolDef], sink: Diagnostics,
                     sent_by_trees: Iterable[str] = ()) -> None:
    """A message a protocol waits for (a transition, bids or offers) that no
    role of any protocol sends, nor any behaviour's ``send`` action
    (``sent_by_trees``), can never come: ``protocol-never-sent``."""
    sent: set[str] = set(sent_by_trees)
    for p in protocols.values():
        for _r, _s, t in p.transitions():
            for a in t.actions:
                if isinstance(a, Send):
                    sent.add(a.message)
                elif isinstance(a, Award):
                    sent.add(a.winner)
                    if a.others:
                        sent.add(a.others)
    for p in protocols.values():
        for _role, _s, t in p.transitions():
            for kind in t.kinds:
                if kind not in sent:
                    _never(sink, t.mark, kind, f"{t.where}.message", sent)
        for role in p.roles.values():
            if role.offers is not None and role.offers.message not in sent:
                _never(sink, role.offers.mark, role.offers.message,
                       f"protocols.{p.name}.roles.{role.name}.offers", sent)
            for s in role.states.values():
                if s.bids is not None and s.bids.accept not in sent:
                    _never(sink, s.bids.mark, s.bids.accept,
                           f"protocols.{p.name}.roles.{role.name}.states.{s.name}.bids", sent)


def _never(sink: Diagnostics, mark: Mark, kind: str, where: str, sent: set[str]) -> None:
    sink.error(mark, "protocol-never-sent",
               f"'{kind}' is waited for, but no role of any protocol and no send action "
               "sends it: the role would wait forever", hint=did_you_mean(kind, sent)
               or (f"sent: {', '.join(sorted(sent))}" if sent else "nothing is sent"),
               key_path=where)



# -- semantics: messages, fields, expressions ------------------------------------------------
#: What ``msg.`` reads besides a message's declared fields.
MESSAGE_BUILTINS: Final[Mapping[str, str]] = {"sender": "id", "kind": "str", "to": "id"}


def check_semantics(p: ProtocolDef, types: TypeRegistry, variables: Mapping[str, str],
                    functions: FunctionRegistry, sink: Diagnostics) -> None:
    """Check ``p`` against the declared messages and variables and compile its
    expressions (each :class:`Expr` gets ``compiled``); every problem located."""
    declared = types.message_types
    kinds = _named_kinds(p)
    for kind, (mark, where) in kinds.items():
        if kind not in declared:
            sink.error(mark, "unknown-message", f"unknown message type '{kind}'",
                       hint=did_you_mean(kind, declared)
                       or "declare it under 'messages:' in a rule file", key_path=where)
        elif p.conversation and p.conversation not in declared[kind].fields:
            sink.error(mark, "protocol-conversation-field",
                       f"message '{kind}' has no field '{p.conversation}', the conversation "
                       f"of protocol '{p.name}'",
                       hint=f"declare '{p.conversation}: id' in its fields", key_path=where)
    p.message_fields = {k: tuple(declared[k].fields) for k in kinds if k in declared}
    p.field_kinds = {k: _fields_of(k, declared) for k in kinds if k in declared}
    params = dict.fromkeys(p.params, "float")
    compile_one = _Compiler(types, variables, functions, params, sink)
    for role in p.roles.values():
        offer = _offer_fields(role, declared)
        if role.bid is not None:
            compile_one(role.bid, "number", offer)
        for s in role.states.values():
            if s.bids is not None:
                _check_bids(s.bids, declared, sink,
                            f"protocols.{p.name}.roles.{role.name}.states.{s.name}.bids")
        for t in [*(t for s in role.states.values() for t in s.on), *role.any]:
            message = _transition_fields(t, offer, declared)
            if t.guard is not None:
                compile_one(t.guard, "bool", message)
            for a in t.actions:
                _check_action(a, p, compile_one, message, variables, declared, sink)


class _Compiler:
    def __init__(self, types: TypeRegistry, variables: Mapping[str, str],
                 functions: FunctionRegistry, params: Mapping[str, str],
                 sink: Diagnostics) -> None:
        self.types, self.variables, self.functions = types, variables, functions
        self.params, self.sink = params, sink

    def __call__(self, e: Expr, kind: str | None, message: Mapping[str, str] | None,
                 code: str = "expr-type") -> None:
        span = e.node.span
        compiled = compile_condition(
            e.text, origin=e.node.mark if span is None else span.mark, style=e.node.style,
            types=self.types, functions=self.functions, params=dict(self.params),
            variables=dict(self.variables), message=message, diagnostics=self.sink,
            key_path=e.where, expect=None, block_indent=None if span is None else span.indent,
            source=None if span is None else span.text)
        if compiled is None:
            return
        wanted = accepted_types(kind)
        got = compiled.result_type
        if wanted is not None and got not in wanted and not lenient(got) and got != "none":
            self.sink.error(e.node.mark, code, f"this expression is {got}, but "
                            f"{kind} is wanted here", key_path=e.where)
            return
        e.compiled = compiled


def _named_kinds(p: ProtocolDef) -> dict[str, tuple[Mark, str]]:
    """Every message kind the protocol names, with where it is first named."""
    out: dict[str, tuple[Mark, str]] = {}
    for role in p.roles.values():
        if role.offers is not None:
            out.setdefault(role.offers.message, (role.offers.mark,
                                                 f"protocols.{p.name}.roles.{role.name}.offers"))
        for s in role.states.values():
            if s.bids is not None:
                where = f"protocols.{p.name}.roles.{role.name}.states.{s.name}.bids"
                out.setdefault(s.bids.accept, (s.bids.mark, where))
                if s.bids.refuse:
                    out.setdefault(s.bids.refuse, (s.bids.mark, where))
    for _r, _s, t in p.transitions():
        for kind in t.kinds:
            out.setdefault(kind, (t.mark, f"{t.where}.message"))
        for a in t.actions:
            if isinstance(a, Send):
                out.setdefault(a.message, (a.mark, f"{a.where}.message"))
            elif isinstance(a, Award):
                out.setdefault(a.winner, (a.mark, f"{a.where}.winner"))
                if a.others:
                    out.setdefault(a.others, (a.mark, f"{a.where}.others"))
    return out


def _fields_of(kind: str, declared: Mapping[str, MessageType]) -> dict[str, str]:
    mtype = declared.get(kind)
    return {} if mtype is None else {f: a.kind for f, a in mtype.fields.items()}


def _offer_fields(role: RoleSpec, declared: Mapping[str, MessageType]) -> dict[str, str] | None:
    if role.offers is None:
        return None
    return {**MESSAGE_BUILTINS, **_fields_of(role.offers.message, declared), "bid": "float"}


def _transition_fields(t: Transition, offer: dict[str, str] | None,
                       declared: Mapping[str, MessageType]) -> dict[str, str] | None:
    """What ``msg.`` may read in ``t``: the fields every kind it takes has."""
    if t.trigger == "input":
        return offer
    if t.trigger != "message":
        return None
    common: dict[str, str] | None = None
    for kind in t.kinds:
        fields = _fields_of(kind, declared)
        common = fields if common is None else {
            f: k for f, k in common.items() if fields.get(f) == k}
    return {**MESSAGE_BUILTINS, **(common or {})}


def _check_bids(b: Bids, declared: Mapping[str, MessageType], sink: Diagnostics,
                where: str) -> None:
    fields = _fields_of(b.accept, declared)
    if b.accept in declared and b.value not in fields:
        sink.error(b.mark, "message-unknown-field",
                   f"message '{b.accept}' has no field '{b.value}' to rank bids by",
                   hint=did_you_mean(b.value, fields) or f"its fields: {', '.join(fields)}",
                   key_path=f"{where}.value")
    elif b.accept in declared and kind_type(fields[b.value]) not in ("number", "any"):
        sink.error(b.mark, "message-field-type",
                   f"bids are ranked by a number; field '{b.value}' is {fields[b.value]}",
                   key_path=f"{where}.value")


def _check_action(a: Action, p: ProtocolDef, compile_one: _Compiler,
                  message: Mapping[str, str] | None, variables: Mapping[str, str],
                  declared: Mapping[str, MessageType], sink: Diagnostics) -> None:
    if isinstance(a, Send):
        if isinstance(a.to, Expr):
            compile_one(a.to, "id", message)
        _check_fields(a.message, a.fields, p, compile_one, message, declared, sink, a.where,
                      a.mark)
        if a.reply and message is None:
            sink.error(a.mark, "protocol-action", "'conversation: message' answers a received "
                       "message: only on message or input", key_path=f"{a.where}.conversation")
    elif isinstance(a, Award):
        _check_fields(a.winner, a.fields, p, compile_one, message, declared, sink, a.where,
                      a.mark)
        if a.others:
            _check_fields(a.others, {}, p, compile_one, message, declared, sink, a.where,
                          a.mark)
    elif isinstance(a, SetVars):
        for name, e in a.values.items():
            kind = variables.get(name)
            if kind is None:
                sink.error(e.node.mark, "unknown-variable", f"unknown variable '{name}'",
                           hint=did_you_mean(name, variables) or (
                               f"declared variables: {', '.join(sorted(variables))}"
                               if variables else "declare it under 'variables:'"),
                           key_path=f"{a.where}.{name}")
                continue
            compile_one(e, kind, message)


def _check_fields(kind: str, given: Mapping[str, Expr], p: ProtocolDef, compile_one: _Compiler,
                  message: Mapping[str, str] | None, declared: Mapping[str, MessageType],
                  sink: Diagnostics, where: str, mark: Mark) -> None:
    if kind not in declared:
        return  # reported once, as unknown-message
    fields = _fields_of(kind, declared)
    for name, e in given.items():
        if name == p.conversation:
            sink.error(e.node.mark, "protocol-conversation-field",
                       f"'{name}' is the conversation: the protocol fills it in",
                       key_path=f"{where}.fields.{name}")
        elif name not in fields:
            sink.error(e.node.mark, "message-unknown-field",
                       f"message '{kind}' has no field '{name}'",
                       hint=did_you_mean(name, fields) or (
                           f"its fields: {', '.join(fields)}" if fields
                           else "it declares no fields"), key_path=f"{where}.fields.{name}")
        else:
            compile_one(e, fields[name], message, "message-field-type")
    missing = [f"'{f}' ({k})" for f, k in fields.items()
               if f != p.conversation and f not in given]
    if missing:
        sink.error(mark, "message-missing-field",
                   f"message '{kind}' needs field{'s' if len(missing) > 1 else ''} "
                   + ", ".join(missing), key_path=f"{where}.fields")
