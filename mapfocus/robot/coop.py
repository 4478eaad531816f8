"""Cooperative primitives: the LLBs of the paper's NEGOTIATE and BRING-ITEM-TO-HOME.

They drive the explicit handshake of :mod:`mapfocus.robot.protocol` (a
:class:`~mapfocus.robot.protocol.Caller` and a :class:`~mapfocus.robot.protocol.Volunteer`
per robot, kept in a :class:`CoopSession`) from what the robot's focused map
holds: received messages are ``communication`` objects located EVERYWHERE,
turned back into :class:`~mapfocus.model.messages.Message` s and handed to the state
machines once each; what the machines want to send goes out through the
robot adapter.

=================  =======================================================
action             what it does
=================  =======================================================
``call_for_help``  Call: broadcast a help call about the held item;
                   RUNNING while calling, SUCCESS once a mate is confirmed
``wait_for_mate``  WaitForAMate: SUCCESS when the confirmed mate has declared
                   its support (its heartbeat was heard) and is near
``answer_call``    AnswerYes / AnswerNo: answer the call the Selector's game
                   chose (``choose:``), or play it here among the mates in
                   view (:func:`mapfocus.lang.game.solve`) when the rule has none
``go_to_mate``     GoToMate: wait for the confirm, then go to the leader
``support``        Support: follow the leader until it releases me
``enter_home``     EnterHomeArea: go into the home area and drop the item
``give_up``        drop the item and withdraw the call (after waiting in vain)
``cb_watch_mate``  the guard of a CB role: FAILURE once the mate is lost
=================  =======================================================
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from py_trees.common import Status

from mapfocus.bt.status import FAILURE as _FAILURE
from mapfocus.bt.status import RUNNING as _RUNNING
from mapfocus.bt.status import SUCCESS as _SUCCESS
from mapfocus.errors import HistoryTruncatedError
from mapfocus.lang.game import solve
from mapfocus.lang.manifests import builtin_params
from mapfocus.model.messages import BROADCAST, Message
from mapfocus.model.space import Point, distance2d
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.actions import Action, RobotContext
from mapfocus.robot.protocol import Caller, CallerState, Timing, Volunteer, VolunteerState

__all__ = [
    "COOP_ACTIONS",
    "AnswerCall",
    "CallForHelp",
    "CoopSession",
    "EnterHome",
    "GiveUp",
    "GoToMate",
    "Support",
    "WaitForMate",
    "WatchMate",
]

_FIELDS = ("call", "utility", "concerns", "position")

_IDLE, _CONFIRMED, _BACKOFF = CallerState.IDLE, CallerState.CONFIRMED, CallerState.BACKOFF
_WAITING, _COMMITTED = VolunteerState.WAITING, VolunteerState.COMMITTED
_BUSY = (_WAITING, _COMMITTED)


@dataclass(slots=True)
class CoopSession:
    """One robot's side of the handshake, fed from its focused map."""

    caller: Caller
    volunteer: Volunteer
    seen: set[str] = field(default_factory=set)
    work: int = 0  # joint choices evaluated by the game (charged as computation)
    pumped_at: float = -math.inf
    fm_version: int = 0

    @classmethod
    def of(cls, ctx: RobotContext, timing: Timing | None = None) -> CoopSession:
        session = ctx.extras.get("coop")
        if session is None:
            t = timing or Timing()
            session = cls(Caller(ctx.robot_id, t), Volunteer(ctx.robot_id, t))
            ctx.extras["coop"] = session
        return session

    def pump(self, ctx: RobotContext) -> None:
        """Hand new messages to the machines, send what they want to send
        (once per clock reading: several primitives of one tick share it)."""
        now = ctx.now()
        if now == self.pumped_at:
            return
        self.pumped_at = now
        for obj in self._new_messages(ctx):
            if obj.id in self.seen or obj.attributes.get("sender") == ctx.robot_id:
                continue
            self.seen.add(obj.id)
            msg = _message(obj)
            self.caller.on_message(msg, now)
            self.volunteer.on_message(msg, now)
        caller, volunteer = self.caller, self.volunteer
        # Most robots most of the time neither call nor wait past a deadline:
        # their polls would return nothing and change nothing.
        if not (caller.quiet() and volunteer.quiet(now)):
            for msg in (*caller.poll(now), *volunteer.poll(now)):
                ctx.adapter.send(msg)
        ctx.partner = caller.partner or volunteer.partner

    def _new_messages(self, ctx: RobotContext) -> Iterable[WorldObject]:
        """Communications that entered (or changed in) the focused map since the
        last pump: the map's change log, so the cost follows the traffic."""
        fm = ctx.focused_map
        if fm.type_version("communication") <= self.fm_version:
            # No communication changed since the last pump: skip reading the
            # log (robots moving in view fill it, every step).
            self.fm_version = fm.version
            return ()
        try:
            changes = fm.changes_since(self.fm_version)
        except HistoryTruncatedError:
            self.fm_version = fm.version
            return list(fm.of_type("communication"))
        if changes:
            self.fm_version = changes[-1].version
        return [c.obj for c in changes if c.kind != "delete" and c.obj.type == "communication"]


def _message(obj: WorldObject) -> Message:
    a = obj.attributes
    to = a.get("addressee")
    fields = {k: a[k] for k in _FIELDS if a.get(k) is not None}
    return Message(str(a.get("kind")), str(a.get("sender")), None if to == BROADCAST else to,
                   fields, obj.timestamp)


class _Coop(Action):
    def session(self) -> CoopSession:
        s = CoopSession.of(self.ctx)
        s.pump(self.ctx)
        return s

    def _drop_and_finish(self, s: CoopSession) -> None:
        """Open the gripper and end my call: the mate is released, whoever
        answered is dismissed, and I have no partner any more."""
        self.ctx.adapter.release()
        self.ctx.forget_state()
        for msg in s.caller.finish(self.ctx.now()):
            self.ctx.adapter.send(msg)
        self.ctx.partner = None

    def _near_partner(self, distance: float, *, follow: bool, speed: float) -> Status | None:
        partner = self.ctx.partner
        mate = None if partner is None else self.ctx.focused_map.get(partner)
        if mate is None or not isinstance(mate.location, Point):
            self.ctx.adapter.drive(0.0, 0.0)
            return None
        if follow:
            self._steer(mate.location, speed, distance)
            return _RUNNING
        return self._steer(mate.location, speed, distance)


class CallForHelp(_Coop):
    """Call: broadcast a help call about the item I hold; SUCCESS when a mate is confirmed."""

    primitive = "call_for_help"

    def update(self) -> Status:
        s = self.session()
        now = self.ctx.now()
        self.ctx.adapter.drive(0.0, 0.0)
        if s.caller.state is _IDLE:
            pose = self.ctx.state().pose
            self.ctx.adapter.send(s.caller.call(now, concerns=self.ctx.state().held_item,
                                                position=(pose.x, pose.y)))
        if s.caller.state is _CONFIRMED:
            self.ctx.partner = s.caller.partner
            return _SUCCESS
        return _RUNNING


class WaitForMate(_Coop):
    """WaitForAMate: stand still until the confirmed mate has declared its
    support (its first heartbeat was heard) and is within ``distance``.

    Near is not enough: a mate that is already close when it is confirmed has
    not declared anything yet, and the task rule refuses to move an item
    before it has (:attr:`~mapfocus.robot.protocol.Caller.supported`)."""

    primitive = "wait_for_mate"
    params = builtin_params("wait_for_mate")

    def configure(self, *, distance: float = 0.8) -> None:
        self.distance = distance

    def update(self) -> Status:
        s = self.session()
        self.ctx.adapter.drive(0.0, 0.0)
        if s.caller.state is not _CONFIRMED:
            return _FAILURE
        if not s.caller.supported:
            return _RUNNING  # confirmed, but the world does not count the mate yet
        mate = self.ctx.focused_map.get(s.caller.partner or "")
        if mate is not None and isinstance(mate.location, Point) and distance2d(
                mate.location, self.ctx.state().pose) <= self.distance:
            return _SUCCESS
        return _RUNNING


class AnswerCall(_Coop):
    """AnswerYes / AnswerNo: choose among the calls in view by the game with the
    idle mates I see (utility: minus the distance to the caller), and answer."""

    primitive = "answer_call"
    params = builtin_params("answer_call")

    def configure(self, *, agree: bool = True) -> None:
        self.yes = agree

    def update(self) -> Status:
        s = self.session()
        now = self.ctx.now()
        if s.volunteer.state in _BUSY:
            return _SUCCESS
        calls = {m.sender: m for m in s.volunteer.open_calls(now)}
        if not calls:
            return _FAILURE
        choice, utility = self._chosen(calls) or self._play(s, calls)
        target = calls.get(choice or "") if self.yes else next(iter(calls.values()))
        if target is None or not s.volunteer.consider(target, now):
            return _FAILURE
        self.ctx.adapter.send(s.volunteer.answer(now, yes=self.yes and choice is not None,
                                                 utility=utility))
        return _SUCCESS if self.yes and choice is not None else _FAILURE

    def _chosen(self, calls: dict[str, Message]) -> tuple[str | None, float] | None:
        """The call the Selector's game chose (``choose:`` on its rule), if any."""
        picked = self.ctx.choice
        obj = None if picked is None else self.ctx.focused_map.get(str(picked))
        if obj is None:
            return None
        caller = obj.attributes.get("sender")
        if caller not in calls:
            return None
        return str(caller), _call_utility(self.ctx.state().pose, calls[str(caller)])

    def _play(self, s: CoopSession, calls: dict[str, Message]) -> tuple[str | None, float]:
        me = self.ctx.state()
        where: dict[str, Point] = {self.ctx.robot_id: me.pose}
        for robot in self.ctx.focused_map.of_type("robot"):
            if isinstance(robot.location, Point) and robot.id not in calls:
                where[robot.id] = robot.location

        def utility(player: str, caller: str) -> float:
            return _call_utility(where[player], calls[caller])

        result = solve(where, calls, utility)
        s.work += result.work
        choice = result.choice(self.ctx.robot_id)
        return choice, (utility(self.ctx.robot_id, choice) if choice else -math.inf)


def _call_utility(at: Point, call: Message) -> float:
    """How well a robot at ``at`` fits ``call``: closer is better, and any call
    beats none (the game's threshold is 0); a call without position counts 10 m."""
    pos = call.fields.get("position")
    p = Point(*pos) if isinstance(pos, tuple | list) else None
    return 100.0 - (distance2d(at, p) if p is not None else 10.0)


class GoToMate(_Coop):
    """GoToMate: wait for the leader's confirm, then go within ``distance`` of it."""

    primitive = "go_to_mate"
    params = builtin_params("go_to_mate")

    def configure(self, *, distance: float = 0.6, speed: float = 0.4) -> None:
        self.distance, self.speed = distance, speed

    def update(self) -> Status:
        s = self.session()
        state = s.volunteer.state
        if state is _WAITING:
            self.ctx.adapter.drive(0.0, 0.0)
            return _RUNNING
        if state is not _COMMITTED:
            return _FAILURE
        status = self._near_partner(self.distance, follow=False, speed=self.speed)
        if status is not None:
            return status
        # The leader is out of sight: it waits where it called from, so go there.
        pos = s.volunteer.position
        if isinstance(pos, tuple | list) and len(pos) >= 2:
            self._steer(Point(float(pos[0]), float(pos[1])), self.speed, self.distance)
        return _RUNNING


class Support(_Coop):
    """Support: follow the leader, keeping ``distance``, until it releases me."""

    primitive = "support"
    params = builtin_params("support")

    def configure(self, *, distance: float = 0.5, speed: float = 0.4) -> None:
        self.distance, self.speed = distance, speed

    def update(self) -> Status:
        s = self.session()
        if s.volunteer.state is not _COMMITTED:
            self.ctx.adapter.drive(0.0, 0.0)
            return _SUCCESS  # released: the partnership is over
        self._near_partner(self.distance, follow=True, speed=self.speed)
        return _RUNNING


class EnterHome(_Coop):
    """EnterHomeArea: go into the home area, drop the item, release the mate.

    The item is dropped once the robot is within ``tolerance`` of the home's
    centre, or ``depth`` inside its edge (by the home object's ``radius``,
    when the camera reports one), whichever is reached first: a second pair
    can then drop beside the first instead of queueing for the centre."""

    primitive = "enter_home"
    params = builtin_params("enter_home")

    def configure(self, *, speed: float = 0.3, tolerance: float = 0.2,
                  depth: float = math.inf) -> None:
        self.speed, self.tolerance, self.depth = speed, tolerance, depth

    def update(self) -> Status:
        s = self.session()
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
        self._drop_and_finish(s)
        return _SUCCESS


class GiveUp(_Coop):
    """GiveUp: drop the item I hold and withdraw my call (dismissing whoever
    answered, releasing a confirmed mate): after waiting in vain I am free
    to help the others, so that a team in which everyone holds an item does
    not wait forever."""

    primitive = "give_up"

    def update(self) -> Status:
        s = self.session()
        self.ctx.adapter.drive(0.0, 0.0)
        self._drop_and_finish(s)
        return _SUCCESS


class WatchMate(_Coop):
    """The guard of a CB role: RUNNING while the partnership stands (or is being
    formed), FAILURE once the leader's mate is lost; sets the handshake's timing."""

    __slots__ = ("leader", "timing")

    primitive = "cb_watch_mate"
    params = builtin_params("cb_watch_mate")

    def configure(self, **params: Any) -> None:
        self.leader = bool(params.get("leader"))
        mate_lost = float(params.get("mate_lost", 5.0))
        self.timing = Timing(answer_window=float(params.get("answer_window", 1.0)),
                             call_timeout=float(params.get("call_timeout", 10.0)),
                             confirm_timeout=float(params.get("confirm_timeout", 5.0)),
                             mate_lost=mate_lost, heartbeat=mate_lost / 4)

    def update(self) -> Status:
        s = CoopSession.of(self.ctx, self.timing)
        s.pump(self.ctx)
        if self.leader and s.caller.state is _BACKOFF:
            return _FAILURE
        return _RUNNING


COOP_ACTIONS: tuple[type[Action], ...] = (CallForHelp, WaitForMate, AnswerCall, GoToMate,
                                          Support, EnterHome, GiveUp, WatchMate)

