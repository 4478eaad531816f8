"""The reference CB handshake in Python (mapfocus.testing.handshake, the oracle
of the YAML protocol behaviours/recruit.yaml, see test_protocols.py): unit tests
of each transition, then a team of callers and volunteers talking through the
scripted backend's lossy, reordering, duplicating radio, checking the safety
invariant at every step."""

from __future__ import annotations

import copy
from collections import Counter, defaultdict
from dataclasses import dataclass, field

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapfocus.lang.game import solve
from mapfocus.lang.rules import package_messages
from mapfocus.model.messages import Message
from mapfocus.model.modeler import WorldModeler
from mapfocus.model.objecttypes import value_matches
from mapfocus.model.space import Point, distance2d
from mapfocus.sim.kinematic import RadioModel, RobotSpec, ScriptedRobot, ScriptedWorld
from mapfocus.testing.handshake import (
    Caller,
    CallerState,
    ProtocolError,
    Timing,
    Volunteer,
    VolunteerState,
    call_number,
)

T = Timing(answer_window=0.3, call_timeout=1.0, confirm_timeout=1.0, mate_lost=1.0,
           heartbeat=0.25, recall_delay=0.2)


def yes(v: str, call: str, u: float = 0.0, to: str = "r1") -> Message:
    return Message("answer_yes", v, to, {"call": call, "utility": u})


def kinds(msgs: list[Message]) -> list[tuple[str, str | None]]:
    return [(m.kind, m.addressee) for m in msgs]


def state(machine: Caller | Volunteer) -> CallerState | VolunteerState:
    """The state, read through a call so that type checkers do not carry a
    narrowed state across the calls that change it."""
    return machine.state


# -- the caller ----------------------------------------------------------------------------
def test_a_call_has_a_fresh_id_and_says_what_it_concerns() -> None:
    c = Caller("r1", T)
    m = c.call(1.0, concerns="i-4", position=(2.0, 3.0))
    assert (m.kind, m.broadcast, m.sent_at) == ("help_call", True, 1.0)
    assert dict(m.fields) == {"call": "r1/1", "concerns": "i-4", "position": (2.0, 3.0)}
    assert c.call(1.1).fields["call"] == "r1/2" and state(c) is CallerState.CALLING


def test_the_best_yes_is_confirmed_once_and_the_others_dismissed() -> None:
    c = Caller("r1", T)
    c.call(0.0)
    for v, u in (("r4", 1.0), ("r2", 3.0), ("r3", 3.0)):
        c.on_message(yes(v, "r1/1", u), 0.1)
    c.on_message(Message("answer_no", "r5", "r1", {"call": "r1/1"}), 0.1)
    assert c.poll(0.2) == []  # the window is still open
    sent = c.poll(0.3)
    # r2 and r3 tie on utility: the smaller id wins.
    assert kinds(sent) == [("confirm", "r2"), ("dismiss", "r3"), ("dismiss", "r4")]
    assert (state(c), c.mate, c.partner) == (CallerState.CONFIRMED, "r2", "r2")
    c.on_message(yes("r6", "r1/1", 9.0), 0.35)  # better, but too late: final
    c.on_message(yes("r6", "r1/1", 9.0), 0.36)  # a duplicate: dismissed once
    assert kinds(c.poll(0.4)) == [("dismiss", "r6")]
    assert all(m.kind != "confirm" for m in c.poll(0.5))


def test_stale_and_repeated_answers_are_ignored() -> None:
    c = Caller("r1", T)
    c.call(0.0)
    c.call(0.1)  # the current call is now r1/2
    c.on_message(yes("r2", "r1/1", 5.0), 0.2)  # stale
    c.on_message(Message("answer_no", "r3", "r1", {"call": "r1/2"}), 0.2)
    c.on_message(yes("r3", "r1/2", 5.0), 0.2)  # r3 said no first: the first answer counts
    c.on_message(yes("r4", "r1/2", 1.0, to="r9"), 0.2)  # not for me
    assert c.answers == {}


def test_expected_answers_let_the_caller_decide_before_the_window_closes() -> None:
    c = Caller("r1", T, expected_answers=2)
    c.call(0.0)
    c.on_message(yes("r2", "r1/1"), 0.05)
    assert c.poll(0.1) == []
    c.on_message(Message("answer_no", "r3", "r1", {"call": "r1/1"}), 0.1)
    assert kinds(c.poll(0.1)) == [("confirm", "r2")]


def test_a_caller_nobody_answers_calls_again_with_a_new_id() -> None:
    c = Caller("r1", T)
    first = c.call(0.0)
    assert c.poll(0.99) == []
    again = c.poll(1.0)
    assert [m.kind for m in again] == ["help_call"]
    assert again[0].fields["call"] == "r1/2" != first.fields["call"]
    c.on_message(Message("answer_no", "r2", "r1", {"call": "r1/2"}), 1.1)
    assert [m.fields["call"] for m in c.poll(2.0)] == ["r1/3"]  # a no is no mate either


def test_a_silent_mate_is_lost_released_and_a_new_call_follows() -> None:
    c = Caller("r1", T)
    c.call(0.0)
    c.on_message(yes("r2", "r1/1"), 0.1)
    c.poll(0.3)
    assert kinds(c.poll(0.55)) == [("heartbeat", "r2")]
    c.on_message(Message("heartbeat", "r2", "r1", {"call": "r1/1"}), 0.6)
    c.poll(1.5)
    sent = c.poll(1.61)  # 1.01 s since r2 was heard
    assert kinds(sent) == [("release", "r2")] and state(c) is CallerState.BACKOFF
    assert c.poll(1.7) == []
    assert [m.fields["call"] for m in c.poll(1.81)] == ["r1/2"]


def test_a_mate_that_releases_sends_the_caller_back_to_calling() -> None:
    c = Caller("r1", T)
    c.call(0.0)
    c.on_message(yes("r2", "r1/1"), 0.1)
    c.poll(0.3)
    c.on_message(Message("release", "r3", "r1", {"call": "r1/1"}), 0.4)  # not the mate
    assert state(c) is CallerState.CONFIRMED
    c.on_message(Message("release", "r2", "r1", {"call": "r1/1"}), 0.4)
    assert state(c) is CallerState.BACKOFF and c.mate is None


def test_finish_releases_the_mate_or_dismisses_pending_yeses() -> None:
    c = Caller("r1", T)
    c.call(0.0)
    c.on_message(yes("r2", "r1/1"), 0.1)
    assert kinds(c.finish(0.2)) == [("dismiss", "r2")] and state(c) is CallerState.IDLE
    c.call(1.0)
    c.on_message(yes("r3", "r1/2"), 1.1)
    c.poll(1.3)
    with pytest.raises(ProtocolError):
        c.call(1.4)  # one partnership at a time
    assert kinds(c.finish(1.5)) == [("release", "r3")]
    assert c.poll(5.0) == []  # IDLE sends nothing


# -- the volunteer -------------------------------------------------------------------------
def call_msg(sender: str = "r1", n: int = 1) -> Message:
    return Message("help_call", sender, None, {"call": f"{sender}/{n}", "concerns": "i-1",
                                               "position": (1.0, 2.0)})


def committed(v: Volunteer, now: float = 0.0) -> Volunteer:
    assert v.consider(call_msg(), now)
    v.answer(now, yes=True)
    v.on_message(Message("confirm", "r1", v.robot_id, {"call": "r1/1"}), now + 0.1)
    return v


def test_a_volunteer_considers_one_new_call_and_answers_it() -> None:
    v = Volunteer("r2", T)
    assert not v.consider(Message("heartbeat", "r1", None, {"call": "r1/1"}), 0.0)
    assert not v.consider(call_msg("r2"), 0.0)  # its own
    assert v.consider(call_msg(), 0.0)
    assert (state(v), v.leader, v.concerns, v.position) == (
        VolunteerState.CONSIDERING, "r1", "i-1", (1.0, 2.0))
    m = v.answer(0.1, yes=True, utility=-2.0)
    assert (m.kind, m.addressee, dict(m.fields)) == (
        "answer_yes", "r1", {"call": "r1/1", "utility": -2.0})
    assert not v.consider(call_msg("r3"), 0.2)  # waiting for one call at a time
    assert not Volunteer("r2", T).consider(call_msg(n=0), 0.0)  # not a call id


def test_answering_no_frees_and_the_call_is_never_answered_twice() -> None:
    v = Volunteer("r2", T)
    v.consider(call_msg(), 0.0)
    m = v.answer(0.0, yes=False)
    assert m.kind == "answer_no" and state(v) is VolunteerState.FREE
    assert not v.consider(call_msg(), 0.1)  # a duplicate of the same call
    assert v.consider(call_msg(n=2), 0.1)  # the caller's next call is new
    with pytest.raises(ProtocolError):
        Volunteer("r3", T).answer(0.0, yes=True)


def test_a_confirm_commits_only_its_addressee_for_the_call_it_waits_on() -> None:
    v = Volunteer("r2", T)
    v.consider(call_msg(), 0.0)
    v.answer(0.0, yes=True)
    v.on_message(Message("confirm", "r1", None, {"call": "r1/1"}), 0.1)  # broadcast: no
    v.on_message(Message("confirm", "r1", "r3", {"call": "r1/1"}), 0.1)  # not me
    assert state(v) is VolunteerState.WAITING
    v.on_message(Message("confirm", "r1", "r2", {"call": "r1/1"}), 0.2)
    assert (state(v), v.partner) == (VolunteerState.COMMITTED, "r1")
    v.on_message(Message("confirm", "r1", "r2", {"call": "r1/1"}), 0.3)  # duplicate
    assert state(v) is VolunteerState.COMMITTED


def test_a_volunteer_is_free_within_confirm_timeout_when_the_confirm_is_lost() -> None:
    v = Volunteer("r2", T)
    v.consider(call_msg(), 5.0)
    v.answer(5.0, yes=True)
    assert v.poll(5.99) == [] and state(v) is VolunteerState.WAITING
    v.poll(6.0)
    assert state(v) is VolunteerState.FREE
    # The confirm arrives after all: it is refused, and the caller is told.
    v.on_message(Message("confirm", "r1", "r2", {"call": "r1/1"}), 6.1)
    assert state(v) is VolunteerState.FREE
    assert kinds(v.poll(6.1)) == [("release", "r1")]


def test_dismiss_frees_a_waiting_volunteer() -> None:
    v = Volunteer("r2", T)
    v.consider(call_msg(), 0.0)
    v.answer(0.0, yes=True)
    v.on_message(Message("dismiss", "r1", "r2", {"call": "r1/0"}), 0.1)  # other call
    assert state(v) is VolunteerState.WAITING
    v.on_message(Message("dismiss", "r1", "r2", {"call": "r1/1"}), 0.1)
    assert state(v) is VolunteerState.FREE


def test_considering_expires_when_nobody_decides() -> None:
    v = Volunteer("r2", T)
    v.consider(call_msg(), 0.0)
    assert v.consider(call_msg("r3"), 0.1)  # nothing promised yet: switch
    v.poll(1.1)
    assert state(v) is VolunteerState.FREE


def test_a_committed_supporter_beats_and_goes_free_when_the_leader_is_silent() -> None:
    v = committed(Volunteer("r2", T))
    assert kinds(v.poll(0.1)) == [("heartbeat", "r1")]
    assert v.poll(0.2) == []
    assert kinds(v.poll(0.35)) == [("heartbeat", "r1")]
    v.on_message(Message("heartbeat", "r1", "r2", {"call": "r1/1"}), 0.5)
    v.poll(1.5)
    assert state(v) is VolunteerState.COMMITTED
    assert kinds(v.poll(1.51)) == [("release", "r1")]
    assert state(v) is VolunteerState.FREE and v.partner is None


def test_release_from_the_leader_and_quit_end_a_partnership() -> None:
    v = committed(Volunteer("r2", T))
    v.on_message(Message("release", "r1", "r2", {"call": "r1/1"}), 0.2)
    assert state(v) is VolunteerState.FREE
    w = committed(Volunteer("r3", T))
    assert kinds(w.quit(0.2)) == [("release", "r1")] and state(w) is VolunteerState.FREE


def test_open_calls_are_the_newest_fresh_unanswered_call_of_each_caller() -> None:
    v = Volunteer("r2", T)
    for m in (call_msg("r3"), call_msg("r1", 1), call_msg("r1", 2), call_msg("r1", 1)):
        v.on_message(m, 0.0)
    assert [m.fields["call"] for m in v.open_calls(0.5)] == ["r1/2", "r3/1"]
    v.consider(call_msg("r3"), 0.5)
    v.answer(0.5, yes=False)
    assert [m.fields["call"] for m in v.open_calls(0.5)] == ["r1/2"]
    assert v.open_calls(1.0) == []  # older than call_timeout


def test_timing_is_checked() -> None:
    with pytest.raises(ProtocolError):
        Timing(answer_window=3.0, call_timeout=2.0)
    with pytest.raises(ProtocolError):
        Timing(mate_lost=0.5, heartbeat=0.5)
    with pytest.raises(ProtocolError):
        Timing(heartbeat=float("nan"))
    assert call_number("a/b/7") == 7


def test_messages_become_valid_communication_objects() -> None:
    from mapfocus.model.messages import as_world_object
    from mapfocus.model.modeler import Upsert

    wm = WorldModeler(types=package_messages().copy())
    c, v = Caller("r1", T), Volunteer("r2", T)
    call = c.call(0.0, concerns="i-1", position=(1.0, 1.0))
    v.consider(call, 0.0)
    msgs = [call, v.answer(0.0, yes=True, utility=1.0)]
    c.on_message(msgs[1], 0.1)
    msgs += c.poll(0.3)
    numbered = [Message(m.kind, m.sender, m.addressee, m.fields, m.sent_at, i + 1)
                for i, m in enumerate(msgs)]
    wm.apply([Upsert(as_world_object(m)) for m in numbered])
    assert sorted(o.attributes["kind"] for o in wm.view.snapshot().values()) == [
        "answer_yes", "confirm", "help_call"]


# -- a team on a lossy radio ---------------------------------------------------------------
@dataclass
class Team:
    """Callers and volunteers on the scripted backend. Volunteers choose which
    call to support by the game over what *they* believe (noisy distances:
    every robot sees a slightly different map)."""

    world: ScriptedWorld
    callers: dict[str, Caller]
    volunteers: dict[str, Volunteer]
    rng: np.random.Generator
    sent: list[tuple[float, Message]] = field(default_factory=list)
    answered_yes_at: dict[str, float] = field(default_factory=dict)
    busy_until: dict[str, float] = field(default_factory=dict)
    partnered_steps: int = 0

    def send(self, robot: ScriptedRobot, msgs: list[Message], now: float) -> None:
        for m in msgs:
            robot.send(m)
            self.sent.append((now, m))

    def step(self) -> None:
        now = self.world.now
        for robot in self.world.robots:  # by id
            rid = robot.robot_id
            inbox = robot.receive()
            if rid in self.callers:
                self._caller(robot, self.callers[rid], inbox, now)
            else:
                self._volunteer(robot, self.volunteers[rid], inbox, now)
        self._check(now)
        self.world.step()

    def _caller(self, robot: ScriptedRobot, c: Caller, inbox: list[Message],
                now: float) -> None:
        for m in inbox:
            c.on_message(m, now)
        out = c.poll(now)
        if c.state is CallerState.IDLE and now >= self.busy_until.get(c.robot_id, 0.0):
            pose = robot.state().pose
            out.append(c.call(now, concerns=f"i-{c.robot_id}", position=(pose.x, pose.y)))
        # Partnerships end after a while (item delivered), and a new call follows.
        if c.state is CallerState.CONFIRMED and self.rng.random() < 0.02:
            out += c.finish(now)
            self.busy_until[c.robot_id] = now + float(self.rng.uniform(0.0, 0.5))
        self.send(robot, out, now)

    def _volunteer(self, robot: ScriptedRobot, v: Volunteer, inbox: list[Message],
                   now: float) -> None:
        for m in inbox:
            v.on_message(m, now)
        out = v.poll(now)
        if v.state is VolunteerState.FREE:
            out += self._decide(robot, v, now)
        if v.state is VolunteerState.COMMITTED and self.rng.random() < 0.003:
            out += v.quit(now)  # a supporter may give up (e.g. low battery)
        self.send(robot, out, now)

    def _decide(self, robot: ScriptedRobot, v: Volunteer, now: float) -> list[Message]:
        calls = {m.sender: m for m in v.open_calls(now)}
        if not calls:
            return []
        mates = [r for r in self.volunteers if self.volunteers[r].state is VolunteerState.FREE]
        noise = {(p, o): float(self.rng.normal(0, 0.3)) for p in mates for o in sorted(calls)}

        def u(p: str, o: str) -> float:
            d = distance2d(self.world.position(p), self.world.position(o))
            return 10.0 - d + noise[p, o]

        choice = solve(mates, calls, u).choice(v.robot_id)
        target = calls[choice] if choice is not None else calls[min(calls)]
        if not v.consider(target, now):
            return []
        answer = v.answer(now, yes=choice is not None, utility=u(v.robot_id, target.sender))
        if answer.kind == "answer_yes":
            self.answered_yes_at[v.robot_id] = now
        return [answer]

    def _check(self, now: float) -> None:
        """The invariants, after every robot's turn."""
        committed_to: defaultdict[str, list[str]] = defaultdict(list)
        for rid, v in self.volunteers.items():
            if v.state is VolunteerState.COMMITTED:
                assert v.call_id is not None
                committed_to[v.call_id].append(rid)
            if v.state is VolunteerState.WAITING:  # impatience is bounded
                assert now - self.answered_yes_at[rid] < T.confirm_timeout
        for call, robots in committed_to.items():
            assert len(robots) == 1, f"{robots} all committed to {call}"
            caller = self.callers[call.rsplit("/", 1)[0]]
            if caller.partner == robots[0] and caller.call_id == call:
                self.partnered_steps += 1


def make_team(seed: int, n: int, radio: RadioModel, *, caller: type[Caller] = Caller,
              volunteer: type[Volunteer] = Volunteer) -> Team:
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.5, 9.5, size=(n, 2))
    specs = [RobotSpec(f"r{i:02d}", (float(x), float(y))) for i, (x, y) in enumerate(xy)]
    world = ScriptedWorld(arena=(10, 10), robots=specs, dt=0.05, seed=seed, radio=radio)
    n_callers = max(1, n // 3)
    ids = [s.robot_id for s in specs]
    callers = {r: caller(r, T) for r in ids[:n_callers]}
    volunteers = {r: volunteer(r, T) for r in ids[n_callers:]}
    return Team(world, callers, volunteers, rng)


def assert_declared(sent: list[tuple[float, Message]]) -> None:
    """Every message sent is of a declared kind, with exactly the declared
    fields, each of its declared kind (rules/messages.yaml)."""
    for _, m in sent:
        declared = package_messages().message_types[m.kind].fields
        assert set(m.fields) == set(declared), m
        assert all(value_matches(declared[k].kind, v) for k, v in m.fields.items()), m


def test_every_message_sent_is_as_declared() -> None:
    team = make_team(3, 9, RadioModel(loss=0.3, reorder=True, duplicate=0.2))
    for _ in range(1500):
        team.step()
    # Every kind was sent.
    assert {m.kind for _, m in team.sent} == set(package_messages().message_types)
    assert_declared(team.sent)


def confirms_per_call(team: Team) -> Counter[str]:
    return Counter(str(m.fields["call"]) for _, m in team.sent if m.kind == "confirm")


@settings(max_examples=80)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 12), loss=st.floats(0.0, 0.6),
       reorder=st.booleans(), jitter=st.integers(0, 3), duplicate=st.floats(0.0, 0.5))
def test_no_call_is_ever_confirmed_twice_or_supported_by_two(
        seed: int, n: int, loss: float, reorder: bool, jitter: int, duplicate: float) -> None:
    radio = RadioModel(loss=loss, reorder=reorder, jitter_ticks=jitter, duplicate=duplicate)
    team = make_team(seed, n, radio)
    for _ in range(800):
        team.step()  # checks the committed-to-one-call invariant at every step
    assert all(k == 1 for k in confirms_per_call(team).values())
    assert_declared(team.sent)
    # Every caller's calls have distinct, increasing ids.
    for c in team.callers:
        ids = [call_number(m.fields["call"]) for _, m in team.sent
               if m.kind == "help_call" and m.sender == c]
        assert ids == sorted(set(ids))  # type: ignore[type-var]


def _fields(machine: Caller | Volunteer) -> dict[str, object]:
    """Every field of the machine (the slots of its classes), copied."""
    names = [name for cls in type(machine).__mro__ for name in getattr(cls, "__slots__", ())]
    assert len(names) > 10
    return {name: copy.deepcopy(getattr(machine, name)) for name in names}


QUIET_POLLS: Counter[str] = Counter()


class _CheckedCaller(Caller):
    """A Caller whose every poll checks what ``quiet()`` promised."""

    __slots__ = ()

    def poll(self, now: float) -> list[Message]:
        quiet, before = self.quiet(), _fields(self)
        out = super().poll(now)
        QUIET_POLLS["caller", quiet] += 1
        if quiet:
            assert out == [] and _fields(self) == before
        return out


class _CheckedVolunteer(Volunteer):
    """A Volunteer whose every poll checks what ``quiet(now)`` promised."""

    __slots__ = ()

    def poll(self, now: float) -> list[Message]:
        quiet, before = self.quiet(now), _fields(self)
        out = super().poll(now)
        QUIET_POLLS["volunteer", quiet] += 1
        if quiet:
            assert out == [] and _fields(self) == before
        return out


@settings(max_examples=25)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 10), loss=st.floats(0.0, 0.6),
       reorder=st.booleans(), duplicate=st.floats(0.0, 0.5))
def test_a_quiet_machine_polls_nothing_and_stays_as_it_was(
        seed: int, n: int, loss: float, reorder: bool, duplicate: float) -> None:
    """``quiet()`` lets the cooperative primitives skip polls: it must only
    say so when the poll would send nothing and change nothing."""
    radio = RadioModel(loss=loss, reorder=reorder, duplicate=duplicate)
    team = make_team(seed, n, radio, caller=_CheckedCaller, volunteer=_CheckedVolunteer)
    for _ in range(300):
        team.step()


def test_quiet_polls_were_seen_both_ways() -> None:
    """The check above is not vacuous: both machines were quiet and not."""
    QUIET_POLLS.clear()
    team = make_team(7, 8, RadioModel(loss=0.2), caller=_CheckedCaller,
                     volunteer=_CheckedVolunteer)
    for _ in range(600):
        team.step()
    assert all(QUIET_POLLS[who, quiet] > 0 for who in ("caller", "volunteer")
               for quiet in (True, False)), QUIET_POLLS


def test_a_reliable_radio_forms_partnerships_and_many_calls() -> None:
    team = make_team(7, 6, RadioModel())
    for _ in range(400):
        team.step()
    confirms = confirms_per_call(team)
    assert len(confirms) >= 3 and set(confirms.values()) == {1}
    assert team.partnered_steps > 100  # caller and supporter agree on each other


def test_volunteers_whose_confirm_is_lost_are_free_within_confirm_timeout() -> None:
    # All unicasts from the caller are lost: every yes goes unconfirmed.
    team = make_team(3, 5, RadioModel())
    lossy_callers = set(team.callers)
    original = team.send

    def drop_confirms(robot: ScriptedRobot, msgs: list[Message], now: float) -> None:
        kept = [m for m in msgs if not (robot.robot_id in lossy_callers and m.kind == "confirm")]
        original(robot, kept, now)
        team.sent += [(now, m) for m in msgs if m not in kept]

    team.send = drop_confirms  # type: ignore[method-assign]
    for _ in range(200):
        team.step()  # WAITING is bounded by confirm_timeout (checked every step)
    assert team.answered_yes_at, "somebody answered yes"
    assert all(v.state is not VolunteerState.COMMITTED for v in team.volunteers.values())


def test_the_same_seed_gives_the_same_conversation() -> None:
    radio = RadioModel(loss=0.3, reorder=True, jitter_ticks=2, duplicate=0.2)
    runs = []
    for _ in range(2):
        team = make_team(11, 8, radio)
        for _ in range(150):
            team.step()
        runs.append((team.world.trace_sha256(), [(t, m.kind, m.sender) for t, m in team.sent]))
    assert runs[0] == runs[1]


def test_call_positions_are_points() -> None:
    team = make_team(1, 3, RadioModel())
    team.step()
    call = next(m for _, m in team.sent if m.kind == "help_call")
    assert Point(*call.fields["position"]) == team.world.position(call.sender)


def test_a_newer_call_from_the_leader_ends_the_partnership() -> None:
    v = committed(Volunteer("r2", T))
    v.on_message(call_msg("r3", 9), 0.2)  # another caller: no effect
    v.on_message(call_msg("r1", 1), 0.2)  # a duplicate of the old call: no effect
    assert state(v) is VolunteerState.COMMITTED
    v.on_message(call_msg("r1", 2), 0.3)  # the leader lost us and calls again
    assert state(v) is VolunteerState.FREE and v.consider(call_msg("r1", 2), 0.3)
