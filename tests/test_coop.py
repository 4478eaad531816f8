"""The cooperative primitives (:mod:`mapfocus.robot.coop`), leaf by leaf.

Each test ticks the primitives of real robots of the kinematic backend
(:mod:`mapfocus.sim.kinematic`): their radio carries the handshake, their
camera fills the focused map. A :class:`Bot` stands for the rest of the
robot's pipeline with everything local: before each tick it runs the
robot's sensors and writes what they report into its focused map, as the
Map Focuser would with focus off.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import pytest
from py_trees.common import Status

from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.messages import Message, as_world_object
from mapfocus.model.modeler import Delete, Upsert
from mapfocus.model.space import Point, distance2d
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.actions import Action, RobotContext
from mapfocus.robot.coop import (
    COOP_ACTIONS,
    AnswerCall,
    CallForHelp,
    CoopSession,
    EnterHome,
    GiveUp,
    GoToMate,
    Support,
    WaitForMate,
    WatchMate,
)
from mapfocus.robot.protocol import CallerState, VolunteerState
from mapfocus.sim.kinematic import CameraSpec, HomeArea, RobotSpec, ScriptedWorld

SUCCESS, FAILURE, RUNNING = Status.SUCCESS, Status.FAILURE, Status.RUNNING
#: The default answer window (s) of the handshake, and the world's step.
ANSWER_WINDOW, DT = 0.5, 0.05


class Bot:
    """One robot: its adapter, a focused map holding all it senses, its context."""

    def __init__(self, world: ScriptedWorld, robot_id: str, *, history: int = 1 << 14) -> None:
        self.robot = world.robot(robot_id)
        self.fm = FocusedMap(history=history)
        self.ctx = RobotContext(robot_id, self.robot, self.fm, np.random.default_rng(0))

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
    def session(self) -> CoopSession:
        return CoopSession.of(self.ctx)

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


def handshake(world: ScriptedWorld, leader: Bot, helper: Bot) -> tuple[CallForHelp, AnswerCall]:
    """The leader calls, the helper answers yes, the leader confirms: both partnered."""
    call, answer = CallForHelp("call", leader.ctx), AnswerCall("answer", helper.ctx)
    for _ in range(40):
        tick(world, [(leader, call), (helper, answer)])
        if helper.session.volunteer.state is VolunteerState.COMMITTED:
            return call, answer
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
        "call_for_help", "wait_for_mate", "answer_call", "go_to_mate", "support",
        "enter_home", "give_up", "cb_watch_mate"]


# -- call_for_help ------------------------------------------------------------------


def test_call_for_help_broadcasts_one_call_about_the_held_item_and_stands_still(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    leader.robot.drive(0.5, 0.0)
    call = CallForHelp("call", leader.ctx)
    events = tick(world, [(leader, call)])
    assert call.status is RUNNING
    assert sends(events, "help_call") == ["send r1#1 help_call to *"]
    assert leader.position == Point(5.0, 5.0)  # the drive was stopped
    [msg] = helper.robot.receive()
    assert (msg.kind, msg.fields["concerns"], msg.fields["position"]) == (
        "help_call", "i1", (5.0, 5.0))
    # Calling: no second call within the call timeout (2 s), and still RUNNING.
    later = [e for _ in range(30) for e in tick(world, [(leader, call)])]
    assert sends(later, "help_call") == [] and call.status is RUNNING


def test_call_for_help_succeeds_once_a_mate_is_confirmed(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    call, answer = CallForHelp("call", leader.ctx), AnswerCall("answer", helper.ctx)
    statuses = []
    for _ in range(int(ANSWER_WINDOW / DT) + 3):
        tick(world, [(leader, call), (helper, answer)])
        statuses.append(call.status)
    # RUNNING while the answer window is open, then SUCCESS with the partner set.
    assert statuses[0] is RUNNING and statuses[-1] is SUCCESS
    assert statuses.index(SUCCESS) >= int(ANSWER_WINDOW / DT)
    assert leader.ctx.partner == "r2" and leader.ctx.state().partner == "r2"
    assert helper.ctx.partner == "r1"


# -- answer_call ----------------------------------------------------------------------


def test_answer_call_fails_and_sends_nothing_without_a_call(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, _leader, helper = pair
    answer = AnswerCall("answer", helper.ctx)
    events = tick(world, [(helper, answer)])
    assert answer.status is FAILURE and not [e for e in events if e.startswith("send")]


def test_answer_call_says_yes_once_and_stays_successful_while_busy(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    call, answer = CallForHelp("call", leader.ctx), AnswerCall("answer", helper.ctx)
    events = [e for _ in range(4) for e in tick(world, [(leader, call), (helper, answer)])]
    assert sends(events, "answer_yes") == ["send r2#1 answer_yes to r1"]
    assert answer.status is SUCCESS
    assert helper.session.volunteer.state is VolunteerState.WAITING
    assert list(leader.session.caller.answers) == ["r2"]


def test_answer_call_with_agree_false_answers_no_and_fails(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    call, answer = CallForHelp("call", leader.ctx), AnswerCall("no", helper.ctx, agree=False)
    events = [e for _ in range(4) for e in tick(world, [(leader, call), (helper, answer)])]
    assert sends(events, "answer_no") == ["send r2#1 answer_no to r1"]
    assert sends(events, "answer_yes") == []
    assert answer.status is FAILURE
    assert helper.session.volunteer.state is VolunteerState.FREE
    assert leader.session.caller.answers == {}


def test_answer_call_plays_the_game_with_the_mates_in_view() -> None:
    """Without a choice from the Selector, the mates in view play the game: the
    closer volunteer takes the call, the farther one stays silent."""
    world = world_of(("r1", (5.0, 5.0)), ("r2", (5.8, 5.0)), ("r3", (7.5, 5.0)),
                     item_at=(5.0, 5.0))
    leader, near, far = Bot(world, "r1"), Bot(world, "r2"), Bot(world, "r3")
    assert leader.robot.grip()
    call = CallForHelp("call", leader.ctx)
    yes_near, yes_far = AnswerCall("a", near.ctx), AnswerCall("a", far.ctx)
    events = [e for _ in range(4) for e in tick(
        world, [(leader, call), (near, yes_near), (far, yes_far)])]
    assert sends(events, "answer_yes") == ["send r2#1 answer_yes to r1"]
    assert not [e for e in events if e.startswith("send r3")]
    assert (yes_near.status, yes_far.status) == (SUCCESS, FAILURE)
    assert near.session.work > 0 and far.session.work > 0  # the game's cost is charged


def test_answer_call_answers_the_call_the_selector_chose() -> None:
    """``ctx.choice`` (the Selector's ``choose:``) names a call's object:
    that call is answered, though another caller is closer."""
    world = world_of(("r1", (2.5, 5.0)), ("r2", (5.0, 5.0)), ("r3", (5.5, 5.0)))
    far, helper, near = Bot(world, "r1"), Bot(world, "r2"), Bot(world, "r3")
    calls = [CallForHelp("call", far.ctx), CallForHelp("call", near.ctx)]
    tick(world, [(far, calls[0]), (near, calls[1])])
    helper.sense()
    [far_call] = [o for o in helper.fm.of_type("communication")
                  if o.attributes["sender"] == "r1"]
    helper.ctx.choice = far_call.id
    answer = AnswerCall("answer", helper.ctx)
    events = tick(world, [(helper, answer)])
    assert sends(events, "answer_yes") == ["send r2#1 answer_yes to r1"]
    assert answer.status is SUCCESS and helper.session.work == 0  # no game was played


def test_answer_call_survives_a_truncated_change_log() -> None:
    """A focused map whose change log no longer reaches back to the last pump:
    the session rereads every communication and still hears the call."""
    world = world_of(("r1", (5.0, 5.0)), ("r2", (7.0, 5.0)), item_at=(5.0, 5.0))
    leader, helper = Bot(world, "r1"), Bot(world, "r2", history=4)
    assert leader.robot.grip()
    answer = AnswerCall("answer", helper.ctx)
    tick(world, [(helper, answer)])  # the session's first pump: nothing yet
    tick(world, [(leader, CallForHelp("call", leader.ctx))])
    for k in range(10):  # traffic that pushes the call out of the 4-entry log
        helper.fm._insert(WorldObject(f"rock{k}", "obstacle", Point(0.0, float(k))))
    events = tick(world, [(helper, answer)])
    assert answer.status is SUCCESS
    assert sends(events, "answer_yes") == ["send r2#1 answer_yes to r1"]


def test_own_messages_are_not_taken_for_calls(pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    """A robot that hears its own call (an echo in its map) does not answer it."""
    world, leader, _helper = pair
    echo = Message("help_call", "r1", None, {"call": "r1/1", "position": (5.0, 5.0)},
                   sent_at=0.0, seq=1)
    leader.fm._insert(as_world_object(echo))
    answer = AnswerCall("answer", leader.ctx)
    events = tick(world, [(leader, answer)])
    assert answer.status is FAILURE and sends(events, "answer_yes") == []


# -- go_to_mate, wait_for_mate, support ---------------------------------------------------


def test_go_to_mate_fails_for_a_robot_that_answered_no_call(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, _leader, helper = pair
    go = GoToMate("go", helper.ctx)
    tick(world, [(helper, go)])
    assert go.status is FAILURE


def test_go_to_mate_waits_for_the_confirm_then_goes_within_distance(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    call, answer = CallForHelp("call", leader.ctx), AnswerCall("answer", helper.ctx)
    go = GoToMate("go", helper.ctx, distance=0.6, speed=0.5)
    tick(world, [(leader, call), (helper, answer)])
    tick(world, [(leader, call), (helper, answer)])
    assert helper.session.volunteer.state is VolunteerState.WAITING
    helper.robot.drive(0.0, 0.5)  # whatever it did before, it waits standing still
    tick(world, [(leader, call), (helper, go)])
    assert go.status is RUNNING and helper.position == Point(7.0, 5.0)
    for _ in range(200):
        tick(world, [(leader, call), (helper, go)])
        if go.status is SUCCESS:
            break
    assert go.status is SUCCESS
    assert helper.session.volunteer.state is VolunteerState.COMMITTED
    assert 0.55 <= distance2d(helper.position, leader.position) <= 0.6


def test_go_to_mate_heads_for_the_call_position_when_the_leader_is_out_of_sight() -> None:
    blind = CameraSpec(range=0.3, fov=None)  # neither robot sees the other
    world = world_of(("r1", (5.0, 5.0)), ("r2", (7.0, 7.0)), item_at=(5.0, 5.0), camera=blind)
    leader, helper = Bot(world, "r1"), Bot(world, "r2")
    assert leader.robot.grip()
    call, _ = handshake(world, leader, helper)
    go = GoToMate("go", helper.ctx, speed=0.4)
    before = distance2d(helper.position, Point(5.0, 5.0))
    for _ in range(20):  # 1 s at 0.4 m/s
        tick(world, [(leader, call), (helper, go)])
    assert go.status is RUNNING
    after = helper.position
    assert before - distance2d(after, Point(5.0, 5.0)) == pytest.approx(0.4, abs=0.03)
    assert after.x == pytest.approx(after.y)  # straight along the diagonal to (5, 5)


def test_wait_for_mate_fails_unconfirmed_then_runs_until_the_mate_is_near(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    wait = WaitForMate("wait", leader.ctx, distance=0.8)
    tick(world, [(leader, wait)])
    assert wait.status is FAILURE  # no confirmed mate yet
    handshake(world, leader, helper)
    go = GoToMate("go", helper.ctx, distance=0.3, speed=0.5)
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
    call, answer = CallForHelp("call", leader.ctx), AnswerCall("answer", helper.ctx)
    while leader.session.caller.state is not CallerState.CONFIRMED:
        tick(world, [(leader, call), (helper, answer)])
    wait = WaitForMate("wait", leader.ctx, distance=0.8)
    support = Support("support", helper.ctx)
    statuses: list[Status] = []
    events: list[str] = []
    for _ in range(10):
        events += tick(world, [(leader, wait), (helper, support)])
        statuses.append(wait.status)
        if wait.status is SUCCESS:
            break
    # Near and confirmed, but not yet declared: RUNNING, then SUCCESS once heard.
    assert statuses[0] is RUNNING and statuses[-1] is SUCCESS
    assert all(s is RUNNING for s in statuses[:-1])
    assert leader.session.caller.supported and leader.position == Point(5.0, 5.0)
    assert sends(events, "heartbeat")[0].startswith("send r2#")  # the mate's came first


def test_support_follows_the_leader_until_it_releases_me(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, helper = pair
    call, _ = handshake(world, leader, helper)
    support = Support("support", helper.ctx, distance=0.5, speed=0.5)
    watch = WatchMate("watch", leader.ctx, leader=True)  # keeps the leader's side alive
    leader.robot.drive(0.0, 0.2)  # the leader moves north; call_for_help is done
    for _ in range(150):
        tick(world, [(leader, watch), (helper, support)])
    assert support.status is RUNNING and watch.status is RUNNING
    # Within the distance, but for the leader's last step (the map is one step old).
    assert distance2d(helper.position, leader.position) <= 0.5 + 0.2 * DT + 1e-9
    assert helper.position.y > 6.0  # it followed the leader north
    tick(world, [(leader, GiveUp("give_up", leader.ctx)), (helper, support)])
    for _ in range(3):
        tick(world, [(helper, support)])
    assert support.status is SUCCESS
    assert helper.ctx.partner is None
    assert helper.session.volunteer.state is VolunteerState.FREE
    assert call.status is SUCCESS  # untouched: it was not ticked again


# -- enter_home, give_up --------------------------------------------------------------------


def test_enter_home_fails_without_a_home_in_the_focused_map(
        pair: tuple[ScriptedWorld, Bot, Bot]) -> None:
    world, leader, _helper = pair  # (5, 5): home, around (1, 1), is out of view
    enter = EnterHome("enter", leader.ctx)
    tick(world, [(leader, enter)])
    assert enter.status is FAILURE and leader.robot.state().held_item == "i1"


def test_enter_home_drops_the_item_at_the_centre_and_releases_the_mate() -> None:
    world = world_of(("r1", (2.5, 2.0)), ("r2", (3.2, 2.0)), item_at=(2.5, 2.0))
    leader, helper = Bot(world, "r1"), Bot(world, "r2")
    assert leader.robot.grip()
    handshake(world, leader, helper)
    enter = EnterHome("enter", leader.ctx, speed=0.5, tolerance=0.2)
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
    assert leader.session.caller.state is CallerState.IDLE


def test_enter_home_with_depth_drops_inside_the_edge_before_the_centre() -> None:
    """``depth`` m inside the edge of the home disc (radius 1 m) is reached first."""
    world = world_of(("r1", (2.5, 1.0)), item_at=(2.5, 1.0))
    leader = Bot(world, "r1")
    assert leader.robot.grip()
    enter = EnterHome("enter", leader.ctx, speed=0.5, tolerance=0.2, depth=0.4)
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
    call, answer = CallForHelp("call", leader.ctx), AnswerCall("answer", helper.ctx)
    for _ in range(3):
        tick(world, [(leader, call), (helper, answer)])
    assert helper.session.volunteer.state is VolunteerState.WAITING
    give_up = GiveUp("give_up", leader.ctx)
    events = tick(world, [(leader, give_up)])
    assert give_up.status is SUCCESS
    assert "release r1 i1" in events and world.delivered == []  # dropped, outside home
    assert leader.robot.state().held_item is None
    assert sends(events, "dismiss") == ["send r1#2 dismiss to r2"]
    assert leader.session.caller.state is CallerState.IDLE
    tick(world, [(helper, answer)])
    assert helper.session.volunteer.state is not VolunteerState.WAITING


# -- cb_watch_mate ----------------------------------------------------------------------


def test_watch_mate_sets_the_timing_of_a_new_session() -> None:
    world = world_of(("r1", (5.0, 5.0)))
    bot = Bot(world, "r1")
    watch = WatchMate("watch", bot.ctx, leader=True, mate_lost=1.0, answer_window=0.2,
                      call_timeout=3.0, confirm_timeout=1.5)
    tick(world, [(bot, watch)])
    timing = bot.session.caller.timing
    assert (timing.mate_lost, timing.heartbeat, timing.answer_window, timing.call_timeout,
            timing.confirm_timeout) == (1.0, 0.25, 0.2, 3.0, 1.5)
    assert bot.session.volunteer.timing is timing


@pytest.mark.parametrize("leader", [True, False])
def test_watch_mate_fails_for_a_leader_once_its_mate_is_lost(
        pair: tuple[ScriptedWorld, Bot, Bot], leader: bool) -> None:
    world, lead, helper = pair
    watch = WatchMate("watch", lead.ctx, leader=leader, mate_lost=1.0)
    tick(world, [(lead, watch)])  # first: the session takes the watch's timing
    call, answer = CallForHelp("call", lead.ctx), AnswerCall("answer", helper.ctx)
    for _ in range(40):  # the watch's answer window is 1 s (20 steps)
        tick(world, [(lead, watch), (lead, call), (helper, answer)])
        if lead.ctx.partner is not None:
            break
    assert watch.status is RUNNING and lead.ctx.partner == "r2"
    statuses = []
    for _ in range(40):  # the helper falls silent: no more heartbeats
        tick(world, [(lead, watch)])
        statuses.append(watch.status)
    assert lead.session.caller.state is CallerState.BACKOFF or (
        lead.session.caller.state is CallerState.CALLING)
    assert lead.ctx.partner is None
    if leader:
        assert FAILURE in statuses
        # ~mate_lost (1 s = 20 steps) after the helper's last heartbeat, not at once.
        assert statuses.index(FAILURE) >= 10
    else:
        assert set(statuses) == {RUNNING}  # only a leader's role ends on a lost mate


def test_a_session_is_kept_per_robot_context() -> None:
    world = world_of(("r1", (5.0, 5.0)), ("r2", (7.0, 5.0)))
    a, b = Bot(world, "r1"), Bot(world, "r2")
    assert CoopSession.of(a.ctx) is CoopSession.of(a.ctx)
    assert CoopSession.of(a.ctx) is not CoopSession.of(b.ctx)
    assert CoopSession.of(a.ctx).caller.robot_id == "r1"
    assert math.isinf(CoopSession.of(b.ctx).pumped_at)
