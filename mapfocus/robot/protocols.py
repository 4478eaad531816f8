"""Running declarative protocols: one state machine per role, per robot.

A protocol declared in YAML (:mod:`mapfocus.lang.protocolspec`, where its
language is described) runs here. Every robot runs each role of the
protocol side by side -- a :class:`RoleMachine` per role, gathered in the
robot's :class:`ProtocolSession` -- and the cooperative primitives
(:mod:`mapfocus.robot.coop`) drive them from the behaviour tree: they
deliver inputs, read states, and send what the machines want to send. The
machines are pure logic over messages and the robot's clock: no behaviour
tree, no backend. This module names no message, state or role: all of them
come from the declaration.

>>> from mapfocus.diagnostics import Diagnostics
>>> from mapfocus.lang.rules import load_rules_text
>>> rules = load_rules_text('''
... version: 1
... kind: behaviours
... messages:
...   ping: {fields: {conv: id}}
...   pong: {fields: {conv: id}}
... protocols:
...   echo:
...     conversation: conv
...     roles:
...       asker:
...         initial: idle
...         states:
...           idle:
...             transitions:
...               - {input: ask, do: [open, {send: {message: ping, to: broadcast}}],
...                  goto: asking}
...           asking:
...             transitions:
...               - {message: pong, goto: idle}
...               - {after: 1.0, goto: idle}
...       answerer:
...         initial: idle
...         states:
...           idle:
...             transitions:
...               - message: ping
...                 conversation: any
...                 do: [{send: {message: pong, to: sender, conversation: message}}]
... ''')
>>> echo = rules.behaviours.protocols["echo"]
>>> a, b = ProtocolSession(echo, "r1"), ProtocolSession(echo, "r2")
>>> fired, sent = a.roles["asker"].deliver("ask", 0.0)
>>> fired, [(m.kind, m.addressee, m.fields) for m in sent], a.roles["asker"].state_name
(True, [('ping', None, {'conv': 'r1/1'})], 'asking')
>>> replies = b.step(sent, 0.1)
>>> [(m.kind, m.addressee, m.fields) for m in replies]
[('pong', 'r1', {'conv': 'r1/1'})]
>>> _ = a.step(replies, 0.2); a.roles["asker"].state_name
'idle'
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from mapfocus.lang.conditions import Condition, WorkCounter
from mapfocus.lang.conditions.evaluation import ConditionView
from mapfocus.lang.protocolspec import (
    TIMED_TRIGGERS,
    Award,
    ConversationStep,
    Expr,
    ProtocolDef,
    RoleSpec,
    Send,
    SetVars,
    StateDef,
    Transition,
)
from mapfocus.lang.variables import stored_value
from mapfocus.model.messages import Message
from mapfocus.model.robotstate import RobotState
from mapfocus.model.worldobject import WorldObject

__all__ = ["ProtocolSession", "ProtocolView", "RoleMachine", "conversation_number"]

_TIMED = TIMED_TRIGGERS

#: Times are floats (a simulated clock is ``tick * dt``): a deadline that falls
#: on a tick must fire on that tick, not one tick late by a rounding error.
_EPS = 1e-9


def _reached(elapsed: float, limit: float) -> bool:
    return elapsed >= limit - _EPS


def _exceeded(elapsed: float, limit: float) -> bool:
    return elapsed > limit + _EPS


def _parsed_number(conversation: str) -> int | None:
    _, sep, n = conversation.rpartition("/")
    return int(n) if sep and n.isdigit() else None


# Roles check every open offer's number on every tick: parse each id once.
_number_of = functools.lru_cache(maxsize=1 << 12)(_parsed_number)


def conversation_number(conversation: object) -> int | None:
    """The ``n`` of a conversation id ``"<initiator>/<n>"`` (None if it is not one).

    >>> conversation_number("r1/12"), conversation_number("team/a/3"), conversation_number(7)
    (12, 3, None)
    """
    return _number_of(conversation) if isinstance(conversation, str) else None


def _as_field(kind: str | None, value: Any) -> Any:
    """A field's value as the message declares it: the condition language's
    numbers are floats, so an ``int`` field takes a whole one as an int; a
    value the field cannot hold (2.5 for an int, a point of bad coordinates)
    leaves it unset (None), as a variable refuses it."""
    try:
        return stored_value(kind or "any", value)
    except ValueError:
        return None


def _rank(value: Any) -> float:
    """A bid's value as a rankable float (junk and NaN rank last)."""
    try:
        u = float(value)
    except (TypeError, ValueError):
        return -math.inf
    return -math.inf if math.isnan(u) else u


class ProtocolView:
    """What a protocol's expressions read: the robot's focused map, state and
    variables (through ``base``), the protocol's parameters, and ``msg``.

    ``state`` may stand for another robot (a player of the offers' game)."""

    __slots__ = ("_base", "_message", "_params", "_state")

    def __init__(self, base: ConditionView | None, params: Mapping[str, float],
                 message: Message | None = None, extra: Mapping[str, Any] | None = None,
                 state: RobotState | None = None) -> None:
        self._base, self._params, self._state = base, params, state
        self._message: dict[str, Any] = {}
        if message is not None:
            self._message = {**message.fields, "sender": message.sender,
                             "kind": message.kind, "to": message.addressee, **(extra or {})}

    @property
    def state(self) -> RobotState:
        if self._state is not None:
            return self._state
        assert self._base is not None, "a protocol view without a robot reads no state"
        return self._base.state

    def objects(self, type_name: str) -> Sequence[WorldObject]:
        return () if self._base is None else self._base.objects(type_name)

    def param(self, name: str) -> Any:
        return self._params.get(name)

    def variable(self, name: str) -> Any:
        return None if self._base is None else self._base.variable(name)

    def message(self, name: str) -> Any:
        return self._message.get(name)


class RoleMachine:
    """One robot's machine for one role of a protocol.

    ``deliver`` takes an input from the tree, ``on_message`` a received
    message, ``poll`` applies the timers; what to send comes back as
    :class:`~mapfocus.model.messages.Message` s (from ``poll`` and
    ``deliver``, which also flush what messages queued)."""

    __slots__ = ("_bids", "_count", "_every", "_joined", "_offers", "_outbox", "_refused",
                 "_timed", "_told", "_tried", "conversation", "heard", "params", "peer",
                 "robot_id", "session", "since", "spec", "state", "variables")

    def __init__(self, spec: RoleSpec, robot_id: str, session: ProtocolSession) -> None:
        self.spec, self.robot_id, self.session = spec, robot_id, session
        self.params = session.params
        self.variables = session.variables
        self.state: StateDef = spec.states[spec.initial]
        self.since = 0.0
        self.heard = 0.0
        self.conversation: str | None = None
        self.peer: str | None = None
        self._count = 0
        self._joined: dict[str, int] = {}          # initiator -> newest conversation joined
        self._offers: dict[str, tuple[Message, float]] = {}  # sender -> newest offer, when
        self._bids: dict[str, float] = {}
        self._refused: set[str] = set()
        self._told: set[str] = set()               # robots sent to in this conversation
        self._every: dict[int, tuple[float, float]] = {}  # transition -> (last, wait)
        self._outbox: list[Message] = []
        # Each state's transitions in the order they are tried (its own, then the
        # role's any:), and the timed ones among them, made once: every robot's
        # machines look them up at every tick.
        self._tried: dict[str, tuple[Transition, ...]] = {
            name: (*st.on, *spec.any) for name, st in spec.states.items()}
        self._timed: dict[str, tuple[Transition, ...]] = {
            name: tuple(t for t in ts if t.trigger in _TIMED) for name, ts in self._tried.items()}

    # -- reading ---------------------------------------------------------------------------
    @property
    def state_name(self) -> str:
        return self.state.name

    @property
    def partner(self) -> str | None:
        """The peer while in a ``partner: true`` state, else None."""
        return self.peer if self.state.partner else None

    @property
    def bids(self) -> dict[str, float]:
        return dict(self._bids)

    def open_offers(self, now: float) -> list[Message]:
        """Offers heard less than ``keep`` seconds ago and newer than any
        conversation joined from their sender, by sender id."""
        offers = self.spec.offers
        if offers is None:
            return []
        keep = self.session.time(offers.keep)
        fresh = [(sender, msg) for sender, (msg, heard) in self._offers.items()
                 if now - heard < keep and not self._stale(msg)]
        fresh.sort(key=lambda pair: pair[0])
        return [msg for _sender, msg in fresh]

    # -- events ----------------------------------------------------------------------------
    def deliver(self, name: str, now: float, offer: Message | None = None,
                extra: Mapping[str, Any] | None = None) -> tuple[bool, list[Message]]:
        """Fire the first transition on input ``name`` whose guard holds
        (``offer`` is its ``msg``, with ``extra`` fields such as ``bid``)."""
        out, self._outbox = self._outbox, []
        for t in self._tried[self.state.name]:
            if t.trigger != "input" or t.name != name:
                continue
            if t.guard is not None and not self._holds(t.guard, offer, extra):
                continue
            out += self._fire(t, now, offer, extra)
            return True, out
        return False, out

    def on_message(self, msg: Message, now: float) -> None:
        """Take in a received message; what to send comes out of :meth:`poll`."""
        me = self.robot_id
        if msg.sender == me or not msg.is_for(me):
            return
        spec, kind = self.spec, msg.kind
        conv = msg.fields.get(self.session.spec.conversation)
        offer_kind = spec.offers.message if spec.offers is not None else None
        if kind == offer_kind:
            self._record_offer(msg, now)
        current = self.conversation is not None and conv == self.conversation
        if current and msg.sender == self.peer and kind != offer_kind:
            self.heard = now  # news of the peer
        bids = self.state.bids
        if bids is not None and current and kind in (bids.accept, bids.refuse):
            who = msg.sender
            if who not in self._bids and who not in self._refused:  # the first answer counts
                if kind == bids.accept:
                    self._bids[who] = _rank(msg.fields.get(bids.value))
                else:
                    self._refused.add(who)
            return
        for t in self._tried[self.state.name]:
            if t.trigger == "message" and kind in t.kinds and self._matches(t, msg, current):
                self._outbox += self._fire(t, now, msg)
                return

    def poll(self, now: float) -> list[Message]:
        """Messages due at ``now``: the first timed transition that is due fires."""
        out, self._outbox = self._outbox, []
        for t in self._timed[self.state.name]:
            if self._due(t, now):
                out += self._fire(t, now)
                break
        return out

    # -- matching --------------------------------------------------------------------------
    def _matches(self, t: Transition, msg: Message, current: bool) -> bool:
        if t.to_me and msg.addressee != self.robot_id:
            return False
        if t.sender == "peer" and (self.peer is None or msg.sender != self.peer):
            return False
        if t.sender == "other" and msg.sender == self.peer:
            return False
        if t.scope == "current" and not current:
            return False
        if t.scope == "newer":
            n = conversation_number(msg.fields.get(self.session.spec.conversation)) or 0
            if n <= self._joined.get(msg.sender, 0):
                return False
        if t.once and msg.sender in self._told:
            return False
        return t.guard is None or self._holds(t.guard, msg)

    def _due(self, t: Transition, now: float) -> bool:
        trigger = t.trigger
        if trigger == "after":
            assert t.time is not None
            if not _reached(now - self.since, self.session.time(t.time)):
                return False
            if t.awards and not self._bids:
                return False
        elif trigger == "silence":
            assert t.time is not None
            if self.peer is None or not _exceeded(now - self.heard, self.session.time(t.time)):
                return False
        elif trigger == "every":
            last, wait = self._every.get(id(t), (self.since, self._first(t)))
            if not _reached(now - last, wait):
                return False
        elif trigger != "when":
            return False
        return t.guard is None or self._holds(t.guard)

    def _first(self, t: Transition) -> float:
        assert t.time is not None
        return self.session.time(t.first if t.first is not None else t.time)

    def _holds(self, e: Expr, msg: Message | None = None,
               extra: Mapping[str, Any] | None = None) -> bool:
        return bool(self._value(e, msg, extra))

    def _value(self, e: Expr, msg: Message | None = None,
               extra: Mapping[str, Any] | None = None) -> Any:
        compiled: Condition | None = e.compiled
        if compiled is None:
            return None  # never checked (a protocol built in code): no value
        return compiled.evaluate(ProtocolView(self.session.view, self.params, msg, extra),
                                 self.session.work)

    # -- firing ----------------------------------------------------------------------------
    def _fire(self, t: Transition, now: float, msg: Message | None = None,
              extra: Mapping[str, Any] | None = None) -> list[Message]:
        out: list[Message] = []
        for a in t.actions:
            if isinstance(a, Send):
                out += self._send(a, now, msg, extra)
            elif isinstance(a, SetVars):
                self._set(a, msg, extra)
            elif isinstance(a, Award):
                out += self._award(a, now, msg, extra)
            else:
                self._step(a, msg)
        if t.trigger == "every":
            self._every[id(t)] = (now, self.session.time(t.time or 0.0))
        if t.goto is not None:
            self._enter(self.spec.states[t.goto], now)
        return out

    def _enter(self, state: StateDef, now: float) -> None:
        self.state, self.since, self.heard = state, now, now
        self._every = {}
        if state.name == self.spec.initial:
            self.conversation = self.peer = None  # home: the conversation is over

    def _step(self, a: ConversationStep, msg: Message | None) -> None:
        if a.step == "open":
            self._count += 1
            self.conversation = f"{self.robot_id}/{self._count}"
            self.peer = None
            self._reset()
        elif a.step == "join" and msg is not None:
            conv = msg.fields.get(self.session.spec.conversation)
            self.conversation = conv if isinstance(conv, str) else None
            self.peer = msg.sender
            self._joined[msg.sender] = conversation_number(conv) or 0
            self._reset()
        elif a.step == "leave":
            self.conversation = self.peer = None

    def _reset(self) -> None:
        self._bids, self._refused, self._told = {}, set(), set()

    def _send(self, a: Send, now: float, msg: Message | None,
              extra: Mapping[str, Any] | None) -> list[Message]:
        conv_field = self.session.spec.conversation
        conv = msg.fields.get(conv_field) if (a.reply and msg is not None) else self.conversation
        fields = {conv_field: conv}
        kinds = self.session.spec.field_kinds.get(a.message, {})
        for name, e in a.fields.items():
            fields[name] = _as_field(kinds.get(name), self._value(e, msg, extra))
        return [self._message(a.message, to, fields, now)
                for to in self._recipients(a.to, msg, extra)]

    def _recipients(self, to: str | Expr, msg: Message | None,
                    extra: Mapping[str, Any] | None) -> list[str | None]:
        if isinstance(to, Expr):
            rid = self._value(to, msg, extra)
            return [rid] if isinstance(rid, str) else []
        if to == "broadcast":
            return [None]
        if to == "bidders":
            return list(sorted(self._bids))
        rid = self.peer if to == "peer" else (msg.sender if msg is not None else None)
        return [] if rid is None else [rid]

    def _message(self, kind: str, to: str | None, fields: dict[str, Any],
                 now: float) -> Message:
        if to is not None:
            self._told.add(to)
        return Message(kind, self.robot_id, to, dict(fields), sent_at=now)

    def _set(self, a: SetVars, msg: Message | None, extra: Mapping[str, Any] | None) -> None:
        kinds = self.session.variable_kinds
        for name, e in a.values.items():
            value = self._value(e, msg, extra)
            try:
                self.variables[name] = stored_value(kinds.get(name, "any"), value)
            except ValueError:
                continue  # a value the variable cannot hold: it keeps the one it had

    def _award(self, a: Award, now: float, msg: Message | None,
               extra: Mapping[str, Any] | None) -> list[Message]:
        bids = self._bids
        winner = min(bids, key=lambda v: (-bids[v], v))
        others = sorted(v for v in bids if v != winner)
        self.peer = winner
        conv_field = self.session.spec.conversation
        fields: dict[str, Any] = {conv_field: self.conversation}
        kinds = self.session.spec.field_kinds.get(a.winner, {})
        for name, e in a.fields.items():
            fields[name] = _as_field(kinds.get(name), self._value(e, msg, extra))
        out = [self._message(a.winner, winner, fields, now)]
        if a.others is not None:
            out += [self._message(a.others, v, {conv_field: self.conversation}, now)
                    for v in others]
        else:
            self._told.update(others)
        return out

    # -- offers ----------------------------------------------------------------------------
    def _record_offer(self, msg: Message, now: float) -> None:
        conv_field = self.session.spec.conversation
        known = self._offers.get(msg.sender)
        n = conversation_number(msg.fields.get(conv_field)) or 0
        if known is None or n > (conversation_number(known[0].fields.get(conv_field)) or 0):
            self._offers[msg.sender] = (msg, now)

    def _stale(self, msg: Message) -> bool:
        n = conversation_number(msg.fields.get(self.session.spec.conversation))
        return n is None or n <= self._joined.get(msg.sender, 0)

    def bid(self, offer: Message, state: RobotState | None = None) -> float | None:
        """How well I (or the robot ``state`` stands for) fit ``offer``, by the
        role's ``bid`` expression; None without one."""
        if self.spec.bid is None or self.spec.bid.compiled is None:
            return None
        view = ProtocolView(self.session.view, self.params, offer, None, state)
        # A bid is a utility: a game charges it as one game_evaluation per pair.
        value = self.spec.bid.compiled.evaluate(view)
        return float(value) if isinstance(value, int | float) else None


class ProtocolSession:
    """One robot's instance of a protocol: a :class:`RoleMachine` per role, in
    the order the protocol declares them, sharing the robot's variables.

    ``params`` are the protocol's parameters with a CB's overrides;
    ``view`` is what expressions read of the robot (None in pure tests);
    ``work``, where its guards charge their evaluation under bounded
    computation (None: free, nothing counted)."""

    def __init__(self, spec: ProtocolDef, robot_id: str, *,
                 params: Mapping[str, float] | None = None,
                 view: ConditionView | None = None,
                 variables: dict[str, Any] | None = None,
                 variable_kinds: Mapping[str, str] | None = None,
                 work: WorkCounter | None = None) -> None:
        self.spec, self.robot_id, self.view, self.work = spec, robot_id, view, work
        self.params: dict[str, float] = {**spec.params, **(params or {})}
        self.variables: dict[str, Any] = {} if variables is None else variables
        self.variable_kinds: Mapping[str, str] = variable_kinds or {}
        self.roles = {name: RoleMachine(r, robot_id, self) for name, r in spec.roles.items()}

    def time(self, t: float | str) -> float:
        """A time of the declaration: seconds, or a parameter's value."""
        return t if isinstance(t, float) else float(self.params.get(t, 0.0))

    @property
    def partner(self) -> str | None:
        """The first role's partner (roles in declaration order)."""
        for role in self.roles.values():
            p = role.partner
            if p is not None:
                return p
        return None

    def on_message(self, msg: Message, now: float) -> None:
        for role in self.roles.values():
            role.on_message(msg, now)

    def poll(self, now: float) -> list[Message]:
        out: list[Message] = []
        for role in self.roles.values():
            out += role.poll(now)
        return out

    def step(self, messages: Iterable[Message], now: float) -> list[Message]:
        """Take in ``messages``, then apply the timers: what to send now."""
        for msg in messages:
            self.on_message(msg, now)
        return self.poll(now)

