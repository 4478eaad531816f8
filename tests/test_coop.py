"""The cooperative primitives (:mod:`mapfocus.robot.coop`), leaf by leaf.

They drive the robots' protocols (here the shipped recruitment handshake,
``behaviours/recruit.yaml``) from the behaviour tree: ``protocol_input``
(Call), ``protocol_wait`` (WaitForAMate), ``protocol_answer`` (AnswerYes /
AnswerNo), ``approach_peer`` (GoToMate), ``follow_peer`` (Support),
``enter_home``, ``give_up`` and ``cb_protocol`` (the guard of a CB role).
Each leaf is parameterised as ``behaviours/foraging.yaml`` does it.

Each test ticks the primitives of real robots of the kinematic backend
(:mod:`mapfocus.sim.kinematic`): their radio carries the handshake, their
camera fills the focused map. A :class:`Bot` stands for the rest of the
robot's pipeline with everything local: before each tick it runs the
robot's sensors and writes what they report into its focused map, as the
Map Focuser would with focus off. Its context holds what
:func:`~mapfocus.robot.compiler.compile_robot` would put there: the
protocol, the kinds of the declared variables and their defaults.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from py_trees.common import Status

from mapfocus.diagnostics import Diagnostics
from mapfocus.errors import MapFocusError
from mapfocus.lang.exprparams import BoundExpr, ExprValue, compile_expr
from mapfocus.lang.protocolspec import ProtocolDef
from mapfocus.lang.rules import load_rules, load_rules_text
from mapfocus.lang.variables import variable_kinds
from mapfocus.lang.yamlsource import ScalarNode
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.messages import Message, as_world_object
from mapfocus.model.modeler import Delete, Upsert
from mapfocus.model.space import Point, distance2d
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.actions import Action, RobotContext
from mapfocus.robot.compiler import RobotView
from mapfocus.robot.coop import (
    COOP_ACTIONS,
    ApproachPeer,
    EnterHome,
    FollowPeer,
    GiveUp,
    ProtocolAnswer,
    ProtocolInput,
    ProtocolWait,
    RobotSessions,
    RunProtocol,
)
from mapfocus.robot.protocols import RoleMachine
from mapfocus.sim.kinematic import CameraSpec, HomeArea, RobotSpec, ScriptedWorld

SUCCESS, FAILURE, RUNNING = Status.SUCCESS, Status.FAILURE, Status.RUNNING
#: The default answer window (s) of the handshake, and the world's step.
ANSWER_WINDOW, DT = 0.5, 0.05

BEHAVIOURS = Path(__file__).resolve().parents[1] / "behaviours"
RULES = load_rules(BEHAVIOURS / "recruit.yaml")
RECRUIT: ProtocolDef = RULES.behaviours.protocols["recruit"]
KINDS = variable_kinds(RULES.variables)
#: The roles of the recruitment handshake each side of a pair drives.
CALLER, VOLUNTEER = "caller", "volunteer"


class Bot:
    """One robot: its adapter, a focused map holding all it senses, its context."""

    def __init__(self, world: ScriptedWorld, robot_id: str, *, history: int = 1 << 14,
                 protocols: dict[str, ProtocolDef] | None = None) -> None:
        self.robot = world.robot(robot_id)
        self.fm = FocusedMap(history=history)
        # What compile_robot puts in a context: the protocols, the variables'
        # kinds, and every declared variable at its default.
        self.ctx = RobotContext(
            robot_id, self.robot, self.fm, np.random.default_rng(0),
            protocols={"recruit": RECRUIT} if protocols is None else protocols,
            variable_kinds=KINDS,
            variables={name: d.default for name, d in RULES.variables.items()})

    def sense(self) -> None:
        """Run every sensor now and write its ops into the focused map."""
        t = self.robot.now()
        for sensor in self.robot.sensors():
            reading = sensor.read(t)
            if reading is not None:
                for op in sensor.interpret(reading, self.fm.snapshot(), t):
                    self.write(op)

    def write(self, op: object) -> None:
        if isinstance(op, Delete):
            if op.object_id in self.fm:
                self.fm._delete(op.object_id)
        elif isinstance(op, Upsert):
            (self.fm._update if op.obj.id in self.fm else self.fm._insert)(op.obj)

    @property
    def sessions(self) -> RobotSessions:
        return RobotSessions.of(self.ctx)

    @property
    def caller(self) -> RoleMachine:
        return self.sessions.session("recruit").roles[CALLER]

    @property
    def volunteer(self) -> RoleMachine:
        return self.sessions.session("recruit").roles[VOLUNTEER]

    @property
    def position(self) -> Point:
        return self.robot.world.position(self.robot.robot_id)


def world_of(*robots: tuple[str, tuple[float, float]], item_at: tuple[float, float] | None = None,
             camera: CameraSpec | None = None) -> ScriptedWorld:
    """A 10 x 10 m arena, home a disc of radius 1 around (1, 1), one item ``i1``;
    the robots' cameras see 3 m all round unless ``camera`` says otherwise."""
    specs = [RobotSpec(rid, pos, max_speed=1.0, camera=camera or CameraSpec(range=3.0, fov=None))
             for rid, pos in robots]
    return ScriptedWorld(arena=(10.0, 10.0), home=HomeArea.corner(2.0),
                         items={} if item_at is None else {"i1": item_at}, robots=specs, dt=DT)


def tick(world: ScriptedWorld, plan: Iterable[tuple[Bot, Action]]) -> list[str]:
    """One step: every bot senses, then its leaves tick in order, then the world
    steps. Returns the events of the step (sends, deliveries, grips, ...)."""
    plan = list(plan)
    for bot in dict.fromkeys(b for b, _ in plan):
        bot.sense()
    for _bot, leaf in plan:
        leaf.tick_once()
    world.step()
    return list(world.trace()[-1].events)


def sends(events: Iterable[str], kind: str) -> list[str]:
    return [e for e in events if e.startswith("send ") and f" {kind} to " in e]


# -- the leaves, parameterised as behaviours/foraging.yaml does it ---------------------


def bound(bot: Bot, text: str, result: str) -> BoundExpr:
    """An expression argument compiled and bound to ``bot``, as compile_robot does."""
    sink = Diagnostics()
    compiled = compile_expr(ExprValue(text, result=result), RULES.types, KINDS,
                            diagnostics=sink)
    assert compiled is not None, [d.format() for d in sink.items]
    return BoundExpr(compiled, RobotView(bot.ctx))


def call(bot: Bot, **params: Any) -> ProtocolInput:
    """Call: deliver ``call`` to the caller, wait until it is confirmed."""
    return ProtocolInput("call", bot.ctx, **{"protocol": "recruit", "role": CALLER,
                                             "input": "call", "until": "confirmed", **params})


def wait_for_mate(bot: Bot, distance: float = 0.8) -> ProtocolWait:
    """WaitForAMate: stand still, confirmed, until the mate declared and is near."""
    until = f"var.declared and any robot where id == me.partner and distance <= {distance}"
    return ProtocolWait("wait", bot.ctx, protocol="recruit", role=CALLER, state="confirmed",
                        until=bound(bot, until, "bool"))


def answer(bot: Bot, *, agree: bool = True) -> ProtocolAnswer:
    """AnswerYes (``agree``) or AnswerNo."""
    return ProtocolAnswer("answer", bot.ctx, protocol="recruit", role=VOLUNTEER, agree=agree)


def go_to_mate(bot: Bot, **params: Any) -> ApproachPeer:
    """GoToMate: wait while ``waiting``, then go to the leader (or where it called from)."""
    return ApproachPeer("go", bot.ctx, **{
        "protocol": "recruit", "role": VOLUNTEER, "waiting": "waiting",
        "engaged": "committed", "fallback": bound(bot, "var.leader_at", "point"), **params})


def support(bot: Bot, **params: Any) -> FollowPeer:
    """Support: follow the leader while committed."""
    return FollowPeer("support", bot.ctx, **{"protocol": "recruit", "role": VOLUNTEER,
                                             "engaged": "committed", **params})


def enter_home(bot: Bot, **params: Any) -> EnterHome:
    return EnterHome("enter", bot.ctx, protocol="recruit", role=CALLER, **params)


def give_up(bot: Bot) -> GiveUp:
    return GiveUp("give_up", bot.ctx, protocol="recruit", role=CALLER)


def watch(bot: Bot, role: str = CALLER, **params: float) -> RunProtocol:
    """The guard of a CB role driving ``role``, with the CB's protocol parameters."""
    return RunProtocol("watch", bot.ctx, protocol="recruit", role=role, cb="BRING-ITEM-TO-HOME",
                       params=params)


def handshake(world: ScriptedWorld, leader: Bot, helper: Bot) -> tuple[ProtocolInput,
                                                                       ProtocolAnswer]:
    """The leader calls, the helper answers yes, the leader confirms: both partnered."""
    c, a = call(leader), answer(helper)
    for _ in range(40):
        tick(world, [(leader, c), (helper, a)])
        if helper.volunteer.state_name == "committed":
            return c, a
    raise AssertionError("no partnership formed")


@pytest.fixture
def pair() -> tuple[ScriptedWorld, Bot, Bot]:
    """r1 holds item i1 at (5, 5); r2 could help, 2 m away."""
    world = world_of(("r1", (5.0, 5.0)), ("r2", (7.0, 5.0)), item_at=(5.0, 5.0))
    leader, helper = Bot(world, "r1"), Bot(world, "r2")
    assert leader.robot.grip()
    return world, leader, helper


# -- the table of the module ----------------------------------------------------------


def test_the_primitives_are_the_ones_the_module_lists() -> None:
    assert [a.primitive for a in COOP_ACTIONS] == [
        "protocol_input", "protocol_wait", "protocol_answer", "approach_peer", "follow_peer",
        "enter_home", "give_up", "cb_protocol"]


def test_the_leaves_here_are_the_llbs_of_foraging() -> None:
    """The helpers above name the protocol, roles, inputs, states and
    expressions that behaviours/foraging.yaml's LLBs do (so the tests keep
    testing what the shipped example runs)."""
    foraging = load_rules(BEHAVIOURS / "foraging.yaml").behaviours.defs
    bot = Bot(world_of(("r1", (5.0, 5.0))), "r1")
    leaves: dict[str, ProtocolInput | ProtocolWait | ProtocolAnswer | ApproachPeer | FollowPeer
                 | EnterHome | GiveUp] = {
        "Call": call(bot), "WaitForAMate": wait_for_mate(bot), "AnswerYes": answer(bot),
        "AnswerNo": answer(bot, agree=False), "GoToMate": go_to_mate(bot),
        "Support": support(bot), "EnterHomeArea": enter_home(bot), "GiveUp": give_up(bot)}
    named = {"input": "input", "until": "until", "state": "state_name", "waiting": "waiting",
             "engaged": "engaged", "fallback": "fallback", "agree": "yes"}
    for llb, leaf in leaves.items():
        d = foraging[llb]
        assert d.action == leaf.primitive, llb
        assert d.with_ is not None, llb
        written = {str(k.value): v.value for k, v in d.with_.entries if isinstance(v, ScalarNode)}
        assert (written["protocol"], written["role"]) == ("recruit", leaf.role), llb
        for key, attr in named.items():
            if key in written:
                mine = getattr(leaf, attr)
                mine = mine.condition.text if isinstance(mine, BoundExpr) else mine
                assert mine == written[key], (llb, key)


# -- protocol_input (Call) ------------------------------------------------------------


def test_call_broadcasts_one_call_about_the_held_item_and_stands_still(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    leader.robot.drive(0.5, 0.0)
    c = call(leader)
    events = tick(world, [(leader, c)])
    assert c.status is RUNNING
    assert sends(events, "help_call") == ["send r1#1 help_call to *"]
    assert leader.position == Point(5.0, 5.0)  # the drive was stopped
    [msg] = helper.robot.receive()
    assert (msg.kind, msg.fields["concerns"], msg.fields["position"], msg.fields["call"]) == (
        "help_call", "i1", Point(5.0, 5.0, 0.0), "r1/1")
    assert leader.ctx.variables["call_position"] == Point(5.0, 5.0)  # the `set` of the call
    # Calling: no second call within the call timeout (2 s), and still RUNNING.
    later = [e for _ in range(30) for e in tick(world, [(leader, c)])]
    assert sends(later, "help_call") == [] and c.status is RUNNING


def test_call_succeeds_once_a_mate_is_confirmed(pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    c, a = call(leader), answer(helper)
    statuses = []
    for _ in range(int(ANSWER_WINDOW / DT) + 3):
        tick(world, [(leader, c), (helper, a)])
        statuses.append(c.status)
    # RUNNING while the answer window is open, then SUCCESS with the partner set.
    assert statuses[0] is RUNNING and statuses[-1] is SUCCESS
    assert statuses.index(SUCCESS) >= int(ANSWER_WINDOW / DT)
    assert leader.ctx.partner == "r2" and leader.ctx.state().partner == "r2"
    assert helper.ctx.partner == "r1"


def test_protocol_input_without_until_succeeds_when_a_transition_fired_else_fails(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    """Without ``until`` the input is a one-shot: SUCCESS when the role's state
    has a transition on it (idle: ``call``), FAILURE when it has none (calling)."""
    world, leader, _helper = pair
    once = call(leader, until="")
    events = tick(world, [(leader, once)])
    assert once.status is SUCCESS and leader.caller.state_name == "calling"
    assert sends(events, "help_call") == ["send r1#1 help_call to *"]
    events = tick(world, [(leader, once)])  # calling has no `call` transition
    assert once.status is FAILURE and sends(events, "help_call") == []
    assert leader.caller.conversation == "r1/1"  # no new call was opened


def test_protocol_input_with_stop_false_leaves_the_drive_alone(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, _helper = pair
    leader.robot.drive(0.5, 0.0)
    c = call(leader, stop=False)
    tick(world, [(leader, c)])
    assert c.status is RUNNING and leader.position.x == pytest.approx(5.0 + 0.5 * DT)


# -- protocol_answer (AnswerYes / AnswerNo) -------------------------------------------


def test_answer_fails_and_sends_nothing_without_a_call(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, _leader, helper = pair
    a = answer(helper)
    events = tick(world, [(helper, a)])
    assert a.status is FAILURE and not [e for e in events if e.startswith("send")]


def test_answer_says_yes_once_and_stays_successful_while_busy(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    c, a = call(leader), answer(helper)
    events = [e for _ in range(4) for e in tick(world, [(leader, c), (helper, a)])]
    assert sends(events, "answer_yes") == ["send r2#1 answer_yes to r1"]
    assert a.status is SUCCESS
    assert helper.volunteer.state_name == "waiting" and helper.volunteer.peer == "r1"
    assert list(leader.caller.bids) == ["r2"]
    # The yes carries the volunteer's bid: 100 minus its distance to the call.
    assert leader.caller.bids["r2"] == pytest.approx(98.0)
    assert helper.ctx.variables["leader_at"] == Point(5.0, 5.0)  # the `set` of accept


def test_answer_with_agree_false_answers_no_and_fails(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    c, a = call(leader), answer(helper, agree=False)
    events = [e for _ in range(4) for e in tick(world, [(leader, c), (helper, a)])]
    assert sends(events, "answer_no") == ["send r2#1 answer_no to r1"]
    assert sends(events, "answer_yes") == []
    assert a.status is FAILURE
    assert helper.volunteer.state_name == "free"
    assert leader.caller.bids == {}


def test_a_declined_call_is_not_answered_again_but_the_next_call_is(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    """The decline path joins the call's conversation: the offer is then
    stale (no second no, and no yes either), until the caller calls anew."""
    world, leader, helper = pair
    c, no = call(leader), answer(helper, agree=False)
    tick(world, [(leader, c), (helper, no)])
    events = tick(world, [(leader, c), (helper, no)])
    assert sends(events, "answer_no") == ["send r2#1 answer_no to r1"]
    assert helper.volunteer.open_offers(helper.ctx.now()) == []
    yes = answer(helper)
    events = tick(world, [(leader, c), (helper, yes)])
    assert yes.status is FAILURE and sends(events, "answer_yes") == []
    # 2 s without a yes: the caller calls again, in a new conversation, and
    # that call is open to the robot that declined the first.
    events = []
    for _ in range(50):
        events += tick(world, [(leader, c), (helper, yes)])
        if yes.status is SUCCESS:
            break
    assert yes.status is SUCCESS
    assert sends(events, "help_call") == ["send r1#2 help_call to *"]
    assert sends(events, "answer_yes") == ["send r2#2 answer_yes to r1"]
    assert helper.volunteer.conversation == leader.caller.conversation == "r1/2"


#: A protocol whose taker accepts an offer only with a bid of 99 or more:
#: 100 minus the distance to the offer's sender, so within 1 m of it.
PICKY = """
version: 1
kind: behaviours
messages:
  offer: {fields: {call: id}}
  take: {fields: {call: id}}
protocols:
  picky:
    conversation: call
    roles:
      offerer:
        initial: idle
        states:
          idle: {transitions: [{input: offer, do: [open, {send: {message: offer, to: broadcast}}],
                                goto: offering}]}
          offering: {transitions: [{after: 5.0, goto: idle}]}
      taker:
        initial: free
        offers: {message: offer, keep: 5.0}
        bid: "100 - dist(me.x, me.y, 5, 5)"
        states:
          free:
            transitions:
              - {input: accept, when: "msg.bid >= 99", do: [join, {send: {message: take}}],
                 goto: taken}
          taken: {transitions: [{after: 5.0, goto: free}]}
"""


def test_answer_fails_when_the_role_refuses_the_accept(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    """Regression (issue 11): an accept whose guard does not hold fires no
    transition; protocol_answer then FAILS (it reported SUCCESS, and the tree
    went on as if the offer had been taken)."""
    world, leader, helper = pair
    picky = dict(load_rules_text(PICKY, "picky.yaml").behaviours.protocols)
    leader.ctx.protocols = helper.ctx.protocols = picky
    offer = ProtocolInput("offer", leader.ctx, protocol="picky", role="offerer", input="offer")
    take = ProtocolAnswer("take", helper.ctx, protocol="picky", role="taker")
    tick(world, [(leader, offer)])
    events = tick(world, [(helper, take)])  # 2 m away: a bid of 98, refused
    assert take.status is FAILURE and sends(events, "take") == []
    taker = RobotSessions.of(helper.ctx).session("picky").roles["taker"]
    assert taker.state_name == "free" and taker.peer is None
    helper.robot.drive(-1.0, 0.0)
    for _ in range(23):  # 1.15 m west: within 1 m of (5, 5)
        tick(world, [])
    helper.robot.drive(0.0, 0.0)
    events = tick(world, [(helper, take)])
    assert take.status is SUCCESS and sends(events, "take") == ["send r2#1 take to r1"]
    assert taker.state_name == "taken"


def test_answer_plays_the_game_with_the_mates_in_view() -> None:
    """Without a choice from the Selector, the mates in view play the game: the
    closer volunteer takes the call, the farther one stays silent."""
    world = world_of(("r1", (5.0, 5.0)), ("r2", (5.8, 5.0)), ("r3", (7.5, 5.0)),
                     item_at=(5.0, 5.0))
    leader, near, far = Bot(world, "r1"), Bot(world, "r2"), Bot(world, "r3")
    assert leader.robot.grip()
    c = call(leader)
    yes_near, yes_far = answer(near), answer(far)
    events = [e for _ in range(4) for e in tick(
        world, [(leader, c), (near, yes_near), (far, yes_far)])]
    assert sends(events, "answer_yes") == ["send r2#1 answer_yes to r1"]
    assert not [e for e in events if e.startswith("send r3")]
    assert (yes_near.status, yes_far.status) == (SUCCESS, FAILURE)
    assert near.sessions.work > 0 and far.sessions.work > 0  # the game's cost is charged


def test_answer_answers_the_call_the_selector_chose() -> None:
    """``ctx.choice`` (the Selector's ``choose:``) names a call's object:
    that call is answered, though another caller is closer."""
    world = world_of(("r1", (2.5, 5.0)), ("r2", (5.0, 5.0)), ("r3", (5.5, 5.0)))
    far, helper, near = Bot(world, "r1"), Bot(world, "r2"), Bot(world, "r3")
    calls = [call(far), call(near)]
    tick(world, [(far, calls[0]), (near, calls[1])])
    helper.sense()
    [far_call] = [o for o in helper.fm.of_type("communication")
                  if o.attributes["sender"] == "r1"]
    helper.ctx.choice = far_call.id
    a = answer(helper)
    events = tick(world, [(helper, a)])
    assert sends(events, "answer_yes") == ["send r2#1 answer_yes to r1"]
    assert a.status is SUCCESS and helper.sessions.work == 0  # no game was played


def test_the_selectors_verdict_is_final_when_its_call_is_gone() -> None:
    """Regression (issue 11): when the Selector's game (``choose:``, with its own
    players filter) chose a call that is no longer open, the answer used to play
    a second game among every mate in view, players or not, and answer another
    call. The Selector's verdict is final: no answer, FAILURE."""
    world = world_of(("r1", (5.0, 5.0)), ("r2", (5.8, 5.0)), item_at=(5.0, 5.0))
    leader, helper = Bot(world, "r1"), Bot(world, "r2")
    assert leader.robot.grip()
    tick(world, [(leader, call(leader))])
    helper.ctx.choice = "msg:r9#1"  # the call the game chose: no longer in the map
    a = answer(helper)
    events = tick(world, [(helper, a)])
    assert a.status is FAILURE
    assert not [e for e in events if e.startswith("send r2")]
    assert helper.sessions.work == 0  # no second game was played


def test_answer_survives_a_truncated_change_log() -> None:
    """A focused map whose change log no longer reaches back to the last pump:
    the session rereads every communication and still hears the call."""
    world = world_of(("r1", (5.0, 5.0)), ("r2", (7.0, 5.0)), item_at=(5.0, 5.0))
    leader, helper = Bot(world, "r1"), Bot(world, "r2", history=4)
    assert leader.robot.grip()
    a = answer(helper)
    tick(world, [(helper, a)])  # the session's first pump: nothing yet
    tick(world, [(leader, call(leader))])
    for k in range(10):  # traffic that pushes the call out of the 4-entry log
        helper.fm._insert(WorldObject(f"rock{k}", "obstacle", Point(0.0, float(k))))
    events = tick(world, [(helper, a)])
    assert a.status is SUCCESS
    assert sends(events, "answer_yes") == ["send r2#1 answer_yes to r1"]


def test_own_messages_are_not_taken_for_calls(pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    """A robot that hears its own call (an echo in its map) does not answer it."""
    world, leader, _helper = pair
    echo = Message("help_call", "r1", None,
                   {"call": "r1/1", "concerns": "i1", "position": Point(5.0, 5.0)},
                   sent_at=0.0, seq=1)
    leader.fm._insert(as_world_object(echo))
    a = answer(leader)
    events = tick(world, [(leader, a)])
    assert a.status is FAILURE and sends(events, "answer_yes") == []
    assert leader.volunteer.open_offers(leader.ctx.now()) == []


# -- approach_peer (GoToMate), protocol_wait (WaitForAMate), follow_peer (Support) -----


def test_approach_peer_fails_for_a_robot_that_answered_no_call(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, _leader, helper = pair
    go = go_to_mate(helper)
    tick(world, [(helper, go)])
    assert go.status is FAILURE


def test_approach_peer_waits_for_the_confirm_then_goes_within_distance(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    c, a = call(leader), answer(helper)
    go = go_to_mate(helper, distance=0.6, speed=0.5)
    tick(world, [(leader, c), (helper, a)])
    tick(world, [(leader, c), (helper, a)])
    assert helper.volunteer.state_name == "waiting"
    helper.robot.drive(0.0, 0.5)  # whatever it did before, it waits standing still
    tick(world, [(leader, c), (helper, go)])
    assert go.status is RUNNING and helper.position == Point(7.0, 5.0)
    for _ in range(200):
        tick(world, [(leader, c), (helper, go)])
        if go.status is SUCCESS:
            break
    assert go.status is SUCCESS
    assert helper.volunteer.state_name == "committed"
    assert 0.55 <= distance2d(helper.position, leader.position) <= 0.6


def test_approach_peer_heads_for_the_call_position_when_the_leader_is_out_of_sight() -> None:
    blind = CameraSpec(range=0.3, fov=None)  # neither robot sees the other
    world = world_of(("r1", (5.0, 5.0)), ("r2", (7.0, 7.0)), item_at=(5.0, 5.0), camera=blind)
    leader, helper = Bot(world, "r1"), Bot(world, "r2")
    assert leader.robot.grip()
    c, _ = handshake(world, leader, helper)
    go = go_to_mate(helper, speed=0.4)
    before = distance2d(helper.position, Point(5.0, 5.0))
    for _ in range(20):  # 1 s at 0.4 m/s
        tick(world, [(leader, c), (helper, go)])
    assert go.status is RUNNING
    after = helper.position
    assert before - distance2d(after, Point(5.0, 5.0)) == pytest.approx(0.4, abs=0.03)
    assert after.x == pytest.approx(after.y)  # straight along the diagonal to (5, 5)


def test_wait_for_mate_fails_unconfirmed_then_runs_until_the_mate_is_near(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    wait = wait_for_mate(leader, distance=0.8)
    tick(world, [(leader, wait)])
    assert wait.status is FAILURE  # no confirmed mate yet
    handshake(world, leader, helper)
    go = go_to_mate(helper, distance=0.3, speed=0.5)
    seen: list[tuple[Status, float]] = []
    for _ in range(100):
        tick(world, [(leader, wait), (helper, go)])
        seen.append((wait.status, distance2d(helper.position, leader.position)))
        if wait.status is SUCCESS:
            break
    assert wait.status is SUCCESS
    # RUNNING while the mate is farther than 0.8 m; SUCCESS from 0.8 m (the map
    # the leader judged from is one step old, hence the margin of one step).
    assert all(d > 0.8 - 0.5 * DT for s, d in seen if s is RUNNING)
    assert seen[-1][1] <= 0.8 and leader.position == Point(5.0, 5.0)


def test_wait_for_mate_waits_for_the_heartbeat_of_a_mate_already_near() -> None:
    """Regression (issue 11): a mate within ``distance`` when it is confirmed
    has not declared its support yet (the confirm is still on the air): the
    leader stands still until it has heard the mate's first heartbeat."""
    world = world_of(("r1", (5.0, 5.0)), ("r2", (5.5, 5.0)), item_at=(5.0, 5.0))
    leader, helper = Bot(world, "r1"), Bot(world, "r2")
    assert leader.robot.grip()
    c, a = call(leader), answer(helper)
    while leader.caller.state_name != "confirmed":
        tick(world, [(leader, c), (helper, a)])
    wait, follow = wait_for_mate(leader, distance=0.8), support(helper)
    statuses: list[Status] = []
    events: list[str] = []
    for _ in range(10):
        events += tick(world, [(leader, wait), (helper, follow)])
        statuses.append(wait.status)
        if wait.status is SUCCESS:
            break
    # Near and confirmed, but not yet declared: RUNNING, then SUCCESS once heard.
    assert statuses[0] is RUNNING and statuses[-1] is SUCCESS
    assert all(s is RUNNING for s in statuses[:-1])
    assert leader.ctx.variables["declared"] is True and leader.position == Point(5.0, 5.0)
    assert sends(events, "heartbeat")[0].startswith("send r2#")  # the mate's came first


def test_protocol_wait_fails_once_the_role_leaves_the_state_it_waits_in(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    """Confirmed, the leader waits; its mate quits (a release): the caller
    backs off, and the wait fails at once, whatever its condition says."""
    world, leader, helper = pair
    handshake(world, leader, helper)
    always = ProtocolWait("wait", leader.ctx, protocol="recruit", role=CALLER,
                          state="confirmed", until=bound(leader, "false", "bool"))
    tick(world, [(leader, always)])
    assert always.status is RUNNING
    quit_ = ProtocolInput("quit", helper.ctx, protocol="recruit", role=VOLUNTEER, input="quit")
    events = tick(world, [(leader, always), (helper, quit_)])
    assert quit_.status is SUCCESS and sends(events, "release") == ["send r2#3 release to r1"]
    tick(world, [(leader, always)])
    assert leader.caller.state_name == "backoff" and always.status is FAILURE


def test_follow_peer_follows_the_leader_until_it_releases_me(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    c, _ = handshake(world, leader, helper)
    follow = support(helper, distance=0.5, speed=0.5)
    guard = watch(leader)  # keeps the leader's side alive
    leader.robot.drive(0.0, 0.2)  # the leader moves north; its call is done
    for _ in range(150):
        tick(world, [(leader, guard), (helper, follow)])
    assert follow.status is RUNNING and guard.status is RUNNING
    # Within the distance, but for the leader's last step (the map is one step old).
    assert distance2d(helper.position, leader.position) <= 0.5 + 0.2 * DT + 1e-9
    assert helper.position.y > 6.0  # it followed the leader north
    tick(world, [(leader, give_up(leader)), (helper, follow)])
    for _ in range(3):
        tick(world, [(helper, follow)])
    assert follow.status is SUCCESS
    assert helper.ctx.partner is None
    assert helper.volunteer.state_name == "free"
    assert c.status is SUCCESS  # untouched: it was not ticked again


# -- enter_home, give_up --------------------------------------------------------------------


def test_enter_home_fails_without_a_home_in_the_focused_map(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, _helper = pair  # (5, 5): home, around (1, 1), is out of view
    enter = enter_home(leader)
    tick(world, [(leader, enter)])
    assert enter.status is FAILURE and leader.robot.state().held_item == "i1"


def test_enter_home_drops_the_item_at_the_centre_and_releases_the_mate() -> None:
    world = world_of(("r1", (2.5, 2.0)), ("r2", (3.2, 2.0)), item_at=(2.5, 2.0))
    leader, helper = Bot(world, "r1"), Bot(world, "r2")
    assert leader.robot.grip()
    handshake(world, leader, helper)
    enter = enter_home(leader, speed=0.5, tolerance=0.2)
    events: list[str] = []
    for _ in range(200):
        events += tick(world, [(leader, enter)])
        if enter.status is SUCCESS:
            break
    assert enter.status is SUCCESS
    assert distance2d(leader.position, Point(1.0, 1.0)) <= 0.2
    assert [(d.item, d.robot) for d in world.delivered] == [("i1", "r1")]
    [release] = sends(events, "release")  # one, after the heartbeats
    assert release.endswith(" release to r2")
    assert leader.ctx.partner is None
    assert leader.caller.state_name == "idle"


def test_enter_home_with_depth_drops_inside_the_edge_before_the_centre() -> None:
    """``depth`` m inside the edge of the home disc (radius 1 m) is reached first."""
    world = world_of(("r1", (2.5, 1.0)), item_at=(2.5, 1.0))
    leader = Bot(world, "r1")
    assert leader.robot.grip()
    enter = enter_home(leader, speed=0.5, tolerance=0.2, depth=0.4)
    for _ in range(200):
        tick(world, [(leader, enter)])
        if enter.status is SUCCESS:
            break
    assert enter.status is SUCCESS
    assert 0.5 <= distance2d(leader.position, Point(1.0, 1.0)) <= 0.6  # 1 - 0.4, not 0.2
    assert [d.item for d in world.delivered] == ["i1"]


def test_give_up_drops_the_item_and_dismisses_whoever_answered(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    c, a = call(leader), answer(helper)
    for _ in range(3):
        tick(world, [(leader, c), (helper, a)])
    assert helper.volunteer.state_name == "waiting"
    g = give_up(leader)
    events = tick(world, [(leader, g)])
    assert g.status is SUCCESS
    assert "release r1 i1" in events and world.delivered == []  # dropped, outside home
    assert leader.robot.state().held_item is None
    assert sends(events, "dismiss") == ["send r1#2 dismiss to r2"]
    assert leader.caller.state_name == "idle"
    tick(world, [(helper, a)])
    assert helper.volunteer.state_name != "waiting"


# -- cb_protocol ----------------------------------------------------------------------


def test_cb_protocol_makes_a_new_session_with_the_cbs_parameters() -> None:
    world = world_of(("r1", (5.0, 5.0)))
    bot = Bot(world, "r1")
    guard = watch(bot, mate_lost=1.0, heartbeat=0.25, answer_window=0.2, call_timeout=3.0,
                  confirm_timeout=1.5)
    tick(world, [(bot, guard)])
    assert guard.status is RUNNING
    session = bot.sessions.session("recruit")
    assert session.params == {"mate_lost": 1.0, "heartbeat": 0.25, "answer_window": 0.2,
                              "call_timeout": 3.0, "confirm_timeout": 1.5,
                              "recall_delay": 0.5}  # the protocol's default
    # Every role of the robot's session shares them.
    assert bot.caller.params is bot.volunteer.params is session.params


@pytest.mark.parametrize("role", [CALLER, VOLUNTEER])
def test_cb_protocol_fails_for_a_caller_once_its_mate_is_lost(
        pair: tuple[ScriptedWorld, Bot, Bot], role: str) -> None:
    world, lead, helper = pair
    # The foraging CB's parameters, with a mate lost after 1 s (heartbeats 4 times as often).
    guard = watch(lead, role, mate_lost=1.0, heartbeat=0.25, answer_window=1.0,
                  call_timeout=10.0, confirm_timeout=5.0)
    tick(world, [(lead, guard)])  # first: the session takes the guard's parameters
    c, a = call(lead), answer(helper)
    for _ in range(40):  # the guard's answer window is 1 s (20 steps)
        tick(world, [(lead, guard), (lead, c), (helper, a)])
        if lead.ctx.partner is not None:
            break
    assert guard.status is RUNNING and lead.ctx.partner == "r2"
    statuses = []
    for _ in range(40):  # the helper falls silent: no more heartbeats
        tick(world, [(lead, guard)])
        statuses.append(guard.status)
    assert lead.caller.state_name in ("backoff", "calling")
    assert lead.ctx.partner is None
    if role == CALLER:
        assert FAILURE in statuses
        # ~mate_lost (1 s = 20 steps) after the helper's last heartbeat, not at once.
        assert statuses.index(FAILURE) >= 10
    else:
        assert set(statuses) == {RUNNING}  # only a state of the role it drives aborts


def test_cb_protocol_fails_at_once_when_its_role_enters_an_aborting_state(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    """A released caller enters ``backoff`` (``aborts: true``): the guard fails
    on that tick, and runs again once the caller calls anew (``calling``)."""
    world, leader, helper = pair
    guard = watch(leader)
    handshake(world, leader, helper)
    tick(world, [(leader, guard)])
    assert guard.status is RUNNING and leader.caller.state.aborts is False
    quit_ = ProtocolInput("quit", helper.ctx, protocol="recruit", role=VOLUNTEER, input="quit")
    tick(world, [(leader, guard), (helper, quit_)])
    tick(world, [(leader, guard)])
    assert leader.caller.state_name == "backoff" and guard.status is FAILURE
    statuses = [guard.status]
    while guard.status is FAILURE and len(statuses) < 40:
        tick(world, [(leader, guard)])
        statuses.append(guard.status)
    # FAILURE for the whole recall delay (0.5 s), then RUNNING: calling again.
    assert statuses.count(FAILURE) == round(0.5 / DT) and statuses[-1] is RUNNING
    assert leader.caller.state_name == "calling"


def test_cb_protocol_fails_in_an_aborting_state_of_any_protocol() -> None:
    """``aborts`` is the protocol's word, not the handshake's: a protocol of
    one role, whose ``give_up`` input leads to an aborting state."""
    rules = load_rules_text("""
version: 1
kind: behaviours
protocols:
  hold:
    conversation: call
    roles:
      holder:
        initial: holding
        states:
          holding: {transitions: [{input: give_up, goto: lost}]}
          lost:
            aborts: true
            transitions: [{after: 1.0, goto: holding}]
""", "hold.yaml")
    world = world_of(("r1", (5.0, 5.0)))
    bot = Bot(world, "r1", protocols=dict(rules.behaviours.protocols))
    guard = RunProtocol("watch", bot.ctx, protocol="hold", role="holder")
    tick(world, [(bot, guard)])
    assert guard.status is RUNNING
    drop = ProtocolInput("drop", bot.ctx, protocol="hold", role="holder", input="give_up")
    tick(world, [(bot, drop), (bot, guard)])
    assert (drop.status, guard.status) == (SUCCESS, FAILURE)
    for _ in range(int(1.0 / DT) + 1):
        tick(world, [(bot, guard)])
    assert guard.status is RUNNING  # back in `holding` after 1 s


# -- mistakes ---------------------------------------------------------------------------


def test_an_unknown_protocol_is_a_clear_error(pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, _helper = pair
    c = ProtocolInput("call", leader.ctx, protocol="recrut", role=CALLER, input="call")
    with pytest.raises(MapFocusError, match="r1: no protocol 'recrut' is declared"):
        tick(world, [(leader, c)])


def test_an_unknown_role_is_a_clear_error(pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, _helper = pair
    guard = watch(leader, "leader")  # the CB's role, not the protocol's
    with pytest.raises(MapFocusError, match="protocol 'recruit' has no role 'leader'"):
        tick(world, [(leader, guard)])


# -- the sessions ---------------------------------------------------------------------


def test_sessions_are_kept_per_robot_context() -> None:
    world = world_of(("r1", (5.0, 5.0)), ("r2", (7.0, 5.0)))
    a, b = Bot(world, "r1"), Bot(world, "r2")
    assert RobotSessions.of(a.ctx) is RobotSessions.of(a.ctx)
    assert RobotSessions.of(a.ctx) is not RobotSessions.of(b.ctx)
    assert RobotSessions.of(a.ctx).session("recruit").robot_id == "r1"
    assert RobotSessions.of(a.ctx).session("recruit") is a.sessions.session("recruit")
    RobotSessions.of(b.ctx).session("recruit")
    assert math.isinf(RobotSessions.of(b.ctx).feeds["recruit"].pumped_at)  # never pumped
    # A robot's variables are its own: its sessions write its context's store.
    assert a.sessions.session("recruit").variables is a.ctx.variables
    assert a.ctx.variables is not b.ctx.variables
