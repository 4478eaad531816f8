"""Cooperative primitives: the leaves that drive a robot's protocols.

A cooperative behaviour's robots agree by a protocol declared in YAML
(:mod:`mapfocus.lang.protocolspec`; the paper's recruitment handshake is
``behaviours/recruit.yaml``), run per robot by
:mod:`mapfocus.robot.protocols`. These leaves connect it to the behaviour
tree: received messages are ``communication`` objects of the focused map,
located EVERYWHERE, turned back into
:class:`~mapfocus.model.messages.Message` s and handed to the robot's
machines once each; what the machines want to send goes out through the
robot adapter. They name no message, state or role of their own: the
behaviour file says which protocol, role, input and states each one means.

===================  =====================================================
action               what it does
===================  =====================================================
``protocol_input``   deliver an input (Call: ``call``), then wait for a state
``protocol_wait``    stand still in a state until a condition holds
                     (WaitForAMate)
``protocol_answer``  answer an offer: the one the Selector's game chose, or
                     the one the game among the mates I see gives me
                     (AnswerYes / AnswerNo)
``approach_peer``    wait, then go to my partner (GoToMate)
``follow_peer``      follow my partner while engaged (Support)
``enter_home``       go into the home area, drop the item, end my part
``give_up``          drop the item and end my part
``cb_protocol``      the guard of a CB role: runs the protocol; FAILURE once
                     the role enters a state that ``aborts``
===================  =====================================================
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from py_trees.common import Status

from mapfocus.bt.status import FAILURE as _FAILURE
from mapfocus.bt.status import RUNNING as _RUNNING
from mapfocus.bt.status import SUCCESS as _SUCCESS
from mapfocus.errors import HistoryTruncatedError, MapFocusError
from mapfocus.lang.exprparams import BoundExpr
from mapfocus.lang.game import solve
from mapfocus.lang.manifests import builtin_params
from mapfocus.model.messages import BROADCAST, Message
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.actions import Action, RobotContext
from mapfocus.robot.protocols import ProtocolSession, RoleMachine

__all__ = [
    "COOP_ACTIONS",
    "ApproachPeer",
    "EnterHome",
    "FollowPeer",
    "GiveUp",
    "ProtocolAnswer",
    "ProtocolInput",
    "ProtocolWait",
    "RobotSessions",
    "RunProtocol",
]


class _RobotView:
    """What a robot's protocol expressions read of it (a
    :class:`~mapfocus.lang.conditions.ConditionView` over its context)."""

    __slots__ = ("_ctx",)

    def __init__(self, ctx: RobotContext) -> None:
        self._ctx = ctx

    @property
    def state(self) -> RobotState:
        return self._ctx.state()

    def objects(self, type_name: str) -> Sequence[WorldObject]:
        return tuple(self._ctx.focused_map.of_type(type_name))

    def param(self, name: str) -> Any:
        return None

    def variable(self, name: str) -> Any:
        return self._ctx.variables.get(name)

    def message(self, name: str) -> Any:
        return None


@dataclass(slots=True)
class _Feed:
    """Where one robot's session is in its focused map's change log."""

    seen: set[str]
    pumped_at: float = -math.inf
    fm_version: int = 0


class RobotSessions:
    """A robot's running protocols (one :class:`ProtocolSession` each), fed
    from its focused map; kept in ``ctx.extras``."""

    __slots__ = ("ctx", "feeds", "sessions", "work")

    def __init__(self, ctx: RobotContext) -> None:
        self.ctx = ctx
        self.sessions: dict[str, ProtocolSession] = {}
        self.feeds: dict[str, _Feed] = {}
        self.work = 0  # joint choices evaluated by the offers' game (charged as computation)

    @classmethod
    def of(cls, ctx: RobotContext) -> RobotSessions:
        found = ctx.extras.get("protocols")
        if found is None:
            found = ctx.extras["protocols"] = cls(ctx)
        assert isinstance(found, RobotSessions)
        return found

    def session(self, name: str, params: Mapping[str, float] | None = None) -> ProtocolSession:
        """The robot's session of protocol ``name``, made on first use with
        ``params`` over the protocol's defaults."""
        s = self.sessions.get(name)
        if s is None:
            spec = self.ctx.protocols.get(name)
            if spec is None:
                raise MapFocusError(f"{self.ctx.robot_id}: no protocol '{name}' is declared")
            s = ProtocolSession(spec, self.ctx.robot_id, params=params,
                                view=_RobotView(self.ctx), variables=self.ctx.variables,
                                variable_kinds=self.ctx.variable_kinds, work=self.ctx.work)
            self.sessions[name] = s
            self.feeds[name] = _Feed(set())
        return s

    def pump(self, name: str) -> ProtocolSession:
        """Hand new messages to the machines of ``name``, send what they want
        to send (once per clock reading: several leaves of one tick share it)."""
        s = self.session(name)
        feed, ctx = self.feeds[name], self.ctx
        now = ctx.now()
        if now == feed.pumped_at:
            return s
        feed.pumped_at = now
        fields = s.spec.message_fields
        for obj in self._new_messages(feed):
            attrs = obj.attributes
            if obj.id in feed.seen or attrs.get("sender") == ctx.robot_id:
                continue
            feed.seen.add(obj.id)
            kind = str(attrs.get("kind"))
            declared = fields.get(kind)
            if declared is not None:  # a kind of another protocol, or none: not ours
                s.on_message(_message(obj, kind, declared), now)
        for msg in s.poll(now):
            ctx.adapter.send(msg)
        ctx.partner = self.partner()
        return s

    def partner(self) -> str | None:
        for s in self.sessions.values():
            p = s.partner
            if p is not None:
                return p
        return None

    def send(self, messages: Iterable[Message]) -> None:
        for msg in messages:
            self.ctx.adapter.send(msg)

    def _new_messages(self, feed: _Feed) -> Iterable[WorldObject]:
        """Communications that entered (or changed in) the focused map since the
        last pump: the map's change log, so the cost follows the traffic."""
        fm = self.ctx.focused_map
        if fm.type_version("communication") <= feed.fm_version:
            # No communication changed since the last pump: skip reading the
            # log (robots moving in view fill it, every step).
            feed.fm_version = fm.version
            return ()
        try:
            changes = fm.changes_since(feed.fm_version)
        except HistoryTruncatedError:
            feed.fm_version = fm.version
            return list(fm.of_type("communication"))
        if changes:
            feed.fm_version = changes[-1].version
        return [c.obj for c in changes if c.kind != "delete" and c.obj.type == "communication"]


def _message(obj: WorldObject, kind: str, declared: tuple[str, ...]) -> Message:
    a = obj.attributes
    to = a.get("addressee")
    fields = {k: a[k] for k in declared if a.get(k) is not None}
    return Message(kind, str(a.get("sender")), None if to == BROADCAST else to, fields,
                   obj.timestamp)


class _ProtocolAction(Action):
    """A leaf bound to role ``role`` of protocol ``protocol``."""

    protocol: str
    role: str

    def bind(self, protocol: str, role: str) -> None:
        self.protocol, self.role = protocol, role

    def machine(self) -> RoleMachine:
        """My machine for the role, after the session took in what is new."""
        s = RobotSessions.of(self.ctx).pump(self.protocol)
        machine = s.roles.get(self.role)
        if machine is None:
            raise MapFocusError(f"protocol '{self.protocol}' has no role '{self.role}'")
        return machine

    def deliver(self, machine: RoleMachine, name: str, offer: Message | None = None,
                extra: Mapping[str, Any] | None = None) -> bool:
        fired, out = machine.deliver(name, self.ctx.now(), offer, extra)
        sessions = RobotSessions.of(self.ctx)
        sessions.send(out)
        self.ctx.partner = sessions.partner()
        return fired

    def _drop_and_end(self, machine: RoleMachine, name: str) -> None:
        """Open the gripper and end my part: the machine tells whoever waits."""
        self.ctx.adapter.release()
        self.ctx.forget_state()
        self.deliver(machine, name)
        self.ctx.partner = None

    def _near_partner(self, partner: str | None, distance: float, *, follow: bool,
                      speed: float) -> Status | None:
        """Steer to ``partner`` (my role's, not another protocol's) where my
        focused map has it; None, standing still, when it has none."""
        mate = None if partner is None else self.ctx.focused_map.get(partner)
        if mate is None or not isinstance(mate.location, Point):
            self.ctx.adapter.drive(0.0, 0.0)
            return None
        if follow:
            self._steer(mate.location, speed, distance)
            return _RUNNING
        return self._steer(mate.location, speed, distance)


class ProtocolInput(_ProtocolAction):
    """Deliver an input to my role's machine; with ``until``, wait for a state."""

    primitive = "protocol_input"
    params = builtin_params("protocol_input")

    def configure(self, *, protocol: str, role: str, input: str, until: str = "",
                  stop: bool = True) -> None:
        self.bind(protocol, role)
        self.input, self.until, self.halt = input, until, stop

    def update(self) -> Status:
        machine = self.machine()
        if self.halt:
            self.ctx.adapter.drive(0.0, 0.0)
        fired = self.deliver(machine, self.input)
        if not self.until:
            return _SUCCESS if fired else _FAILURE
        return _SUCCESS if machine.state_name == self.until else _RUNNING


class ProtocolWait(_ProtocolAction):
    """Stand still in state ``state`` until the condition ``until`` holds."""

    primitive = "protocol_wait"
    params = builtin_params("protocol_wait")

    def configure(self, *, protocol: str, role: str, state: str, until: Any) -> None:
        self.bind(protocol, role)
        self.state_name, self.until = state, until

    def update(self) -> Status:
        machine = self.machine()
        self.ctx.adapter.drive(0.0, 0.0)
        if machine.state_name != self.state_name:
            return _FAILURE
        done = self.until.value() if isinstance(self.until, BoundExpr) else self.until
        return _SUCCESS if done else _RUNNING


class ProtocolAnswer(_ProtocolAction):
    """AnswerYes / AnswerNo: answer an offer my role holds, chosen by the
    Selector's game or by the game among the mates I see (utility: the
    role's ``bid``)."""

    primitive = "protocol_answer"
    params = builtin_params("protocol_answer")

    def configure(self, *, protocol: str, role: str, agree: bool = True,
                  accept: str = "accept", decline: str = "decline") -> None:
        self.bind(protocol, role)
        self.yes, self.accept, self.decline = agree, accept, decline

    def update(self) -> Status:
        machine = self.machine()
        if machine.peer is not None:
            return _SUCCESS  # engaged already: nothing to answer
        offers = {m.sender: m for m in machine.open_offers(self.ctx.now())}
        if not offers:
            return _FAILURE
        if self.ctx.choice is not None:
            # The Selector's game (choose:, with its players and utility) chose
            # for this decision: its verdict is final, never a second game.
            choice, bid = self._chosen(machine, offers) or (None, None)
        else:
            choice, bid = self._play(machine, offers)
        if self.yes and choice is not None:
            # The role may refuse the accept (a guard on the offer): then nothing
            # was answered, and the tree must not go on as if it had been.
            fired = self.deliver(machine, self.accept, offers[choice], {"bid": bid})
            return _SUCCESS if fired else _FAILURE
        if not self.yes:
            target = next(iter(offers.values()))
            self.deliver(machine, self.decline, target, {"bid": machine.bid(target)})
        return _FAILURE

    def _chosen(self, machine: RoleMachine, offers: dict[str, Message]
                ) -> tuple[str | None, float | None] | None:
        """The offer the Selector's game chose (``choose:`` on its rule), if any."""
        picked = self.ctx.choice
        obj = None if picked is None else self.ctx.focused_map.get(str(picked))
        if obj is None:
            return None
        sender = obj.attributes.get("sender")
        if sender not in offers:
            return None
        return str(sender), machine.bid(offers[str(sender)])

    def _play(self, machine: RoleMachine, offers: dict[str, Message]
              ) -> tuple[str | None, float | None]:
        me = self.ctx.state()
        who: dict[str, RobotState] = {self.ctx.robot_id: me}
        for robot in self.ctx.focused_map.of_type("robot"):
            if isinstance(robot.location, Point) and robot.id not in offers:
                who[robot.id] = RobotState(robot.id, robot.location)

        def utility(player: str, sender: str) -> float:
            value = machine.bid(offers[sender], who[player])
            return -math.inf if value is None or math.isnan(value) else value

        result = solve(who, offers, utility)
        RobotSessions.of(self.ctx).work += result.work
        if self.ctx.work is not None:  # bounded computation: the game is deliberation too
            self.ctx.work.evaluations += result.evaluations
            self.ctx.work.comparisons += result.comparisons
        choice = result.choice(self.ctx.robot_id)
        return choice, (utility(self.ctx.robot_id, choice) if choice else None)


class ApproachPeer(_ProtocolAction):
    """GoToMate: wait while ``waiting``, then go within ``distance`` of my partner."""

    primitive = "approach_peer"
    params = builtin_params("approach_peer")

    def configure(self, *, protocol: str, role: str, waiting: str, engaged: str,
                  fallback: Any = None, distance: float = 0.6, speed: float = 0.4) -> None:
        self.bind(protocol, role)
        self.waiting, self.engaged, self.fallback = waiting, engaged, fallback
        self.distance, self.speed = distance, speed

    def update(self) -> Status:
        machine = self.machine()
        state = machine.state_name
        if state == self.waiting:
            self.ctx.adapter.drive(0.0, 0.0)
            return _RUNNING
        if state != self.engaged:
            return _FAILURE
        status = self._near_partner(machine.partner, self.distance, follow=False,
                                    speed=self.speed)
        if status is not None:
            return status
        # The partner is out of sight: go where the fallback says (where it called from).
        pos = self.fallback.value() if isinstance(self.fallback, BoundExpr) else self.fallback
        if isinstance(pos, tuple | list) and len(pos) >= 2:
            self._steer(Point(float(pos[0]), float(pos[1])), self.speed, self.distance)
        return _RUNNING


class FollowPeer(_ProtocolAction):
    """Support: follow my partner, keeping ``distance``, while ``engaged``."""

    primitive = "follow_peer"
    params = builtin_params("follow_peer")

    def configure(self, *, protocol: str, role: str, engaged: str, distance: float = 0.5,
                  speed: float = 0.4) -> None:
        self.bind(protocol, role)
        self.engaged, self.distance, self.speed = engaged, distance, speed

    def update(self) -> Status:
        machine = self.machine()
        if machine.state_name != self.engaged:
            self.ctx.adapter.drive(0.0, 0.0)
            return _SUCCESS  # the partnership is over
        self._near_partner(machine.partner, self.distance, follow=True, speed=self.speed)
        return _RUNNING


class EnterHome(_ProtocolAction):
    """EnterHomeArea: go into the home area, drop the item, end my part.

    The item is dropped once the robot is within ``tolerance`` of the home's
    centre, or ``depth`` inside its edge (by the home object's ``radius``,
    when the camera reports one), whichever is reached first: a second pair
    can then drop beside the first instead of queueing for the centre."""

    primitive = "enter_home"
    params = builtin_params("enter_home")

    def configure(self, *, protocol: str, role: str, input: str = "finish",
                  speed: float = 0.3, tolerance: float = 0.2, depth: float = math.inf) -> None:
        self.bind(protocol, role)
        self.input = input
        self.speed, self.tolerance, self.depth = speed, tolerance, depth

    def update(self) -> Status:
        machine = self.machine()
        homes = [h for h in self.ctx.focused_map.of_type("home") if isinstance(h.location, Point)]
        if not homes:
            return _FAILURE
        target = homes[0].location
        assert isinstance(target, Point)
        radius = homes[0].attributes.get("radius")
        reach = self.tolerance
        if isinstance(radius, int | float) and math.isfinite(self.depth):
            reach = max(reach, float(radius) - self.depth)
        if self._steer(target, self.speed, reach) is _RUNNING:
            return _RUNNING
        self._drop_and_end(machine, self.input)
        return _SUCCESS


class GiveUp(_ProtocolAction):
    """GiveUp: drop the item I hold and end my part (withdraw my call): after
    waiting in vain I am free to help the others, so that a team in which
    everyone holds an item does not wait forever."""

    primitive = "give_up"
    params = builtin_params("give_up")

    def configure(self, *, protocol: str, role: str, input: str = "finish") -> None:
        self.bind(protocol, role)
        self.input = input

    def update(self) -> Status:
        machine = self.machine()
        self.ctx.adapter.drive(0.0, 0.0)
        self._drop_and_end(machine, self.input)
        return _SUCCESS


class RunProtocol(_ProtocolAction):
    """The guard of a CB role: runs my machines of the CB's protocol (made
    with the CB's parameters); FAILURE once my role is in a state that aborts."""

    primitive = "cb_protocol"
    params = builtin_params("cb_protocol")

    def configure(self, *, protocol: str, role: str, cb: str = "",
                  params: Mapping[str, Any] | None = None) -> None:
        self.bind(protocol, role)
        self.cb = cb
        self.overrides = {k: float(v) for k, v in (params or {}).items()}

    def update(self) -> Status:
        # machine() inlined (this guard ticks with every tick of a CB): one
        # look-up of the robot's sessions, not two; the same session, pump and role.
        sessions = RobotSessions.of(self.ctx)
        sessions.session(self.protocol, self.overrides)
        machine = sessions.pump(self.protocol).roles.get(self.role)
        if machine is None:
            raise MapFocusError(f"protocol '{self.protocol}' has no role '{self.role}'")
        return _FAILURE if machine.state.aborts else _RUNNING


COOP_ACTIONS: tuple[type[Action], ...] = (ProtocolInput, ProtocolWait, ProtocolAnswer,
                                          ApproachPeer, FollowPeer, EnterHome, GiveUp,
                                          RunProtocol)
