"""The reference handshake in Python: the oracle of the YAML protocol.

The recruitment handshake of BRING-ITEM-TO-HOME is declared in YAML
(``behaviours/recruit.yaml``) and run by :mod:`mapfocus.robot.protocols`.
This module is the hand-written Python version it replaced, kept only as the
reference of a differential test (``tests/test_protocols.py`` checks that
the YAML protocol sends the same messages at the same times as these
machines, under random traffic with loss, duplication and reordering). No
module of the package imports it (an import-linter contract says so); its
message kinds are those of ``rules/messages.yaml``, written here once.

Two robots are needed to carry an item (section 4): the robot holding it
*calls* for help, the others *answer* yes or no, and the supporter follows
only "after having explicitly declared that it will give such support".
This module is that negotiation (the NEGOTIATE high-level behaviour) as two
message-driven state machines, pure logic: no behaviour tree, no backend, no
clock of its own: called with the current time, they return what to send.

* :class:`Caller` -- the robot that needs help (it holds an item);
* :class:`Volunteer` -- a robot that could support.

>>> t = Timing(answer_window=0.5)
>>> leader, helper = Caller("r1", t), Volunteer("r2", t)
>>> call = leader.call(0.0, concerns="i-3", position=(2.0, 1.0))
>>> call.kind, call.fields["call"], helper.consider(call, 0.1)
('help_call', 'r1/1', True)
>>> leader.on_message(helper.answer(0.1, yes=True, utility=-1.5), 0.2)
>>> sent = leader.poll(0.5)                  # the answer window closed: choose
>>> [(m.kind, m.addressee, m.fields["call"]) for m in sent]
[('confirm', 'r2', 'r1/1')]
>>> helper.on_message(sent[0], 0.6)
>>> helper.state.value, helper.partner, leader.state.value, leader.partner
('committed', 'r1', 'confirmed', 'r2')

Messages
--------
Every message of the handshake carries ``call``, the **call id**
``"<caller id>/<n>"`` (``n`` counts the caller's calls from 1), so that
answers to an old call are recognised as stale. Messages are left
unnumbered (``seq`` 0): the communication device numbers them.

The message kinds are those ``rules/messages.yaml`` declares:
``help_call`` (fields call, concerns, position), ``answer_yes`` (call,
utility), ``answer_no``, ``confirm`` (call, concerns), ``dismiss``,
``release`` and ``heartbeat`` (call).

The call is broadcast; a yes or no goes to the caller, a confirm or a
dismissal to a volunteer, a release or a heartbeat to the mate. The caller
picks the yes with the best ``utility``; a confirm says *you* are my mate
(sent at most once per call id); a release ends the partnership (item
delivered, mate lost, or "I am not your mate").

Caller states
-------------
=========  ==================================  ==================================
state      event                               next state; what it sends
=========  ==================================  ==================================
IDLE       ``call(now)``                       CALLING; ``help_call`` with a new
                                               id
CALLING    ``answer_yes`` / ``answer_no`` for  CALLING; the answer is recorded
           the current id (the first answer    (stale ids and repeats are
           of each sender counts)              ignored)
CALLING    ``poll``: a yes, and                CONFIRMED; ``confirm`` to the best
           ``answer_window`` elapsed or        yes (utility, then id),
           ``expected_answers`` in             ``dismiss`` to the other yeses
CALLING    ``poll``: no yes by                 CALLING; ``help_call`` with a new
           ``call_timeout``                    id
CONFIRMED  ``answer_yes`` from another robot   CONFIRMED; ``dismiss`` to it
CONFIRMED  any message of the call from the    CONFIRMED; the mate was heard now
           mate
CONFIRMED  ``heartbeat`` from the mate         CONFIRMED; the mate has *declared*
                                               its support (:attr:`~Caller.supported`)
CONFIRMED  ``poll``: a ``heartbeat`` period    CONFIRMED; ``heartbeat`` to the
           elapsed                             mate
CONFIRMED  ``release`` from the mate           BACKOFF (the mate gave up)
CONFIRMED  ``poll``: the mate silent for more  BACKOFF; ``release`` to the mate
           than ``mate_lost``
BACKOFF    ``poll``: ``recall_delay`` elapsed  CALLING; ``help_call`` with a new
                                               id
any        ``finish(now)``                     IDLE; ``release`` to the mate, or
                                               ``dismiss`` to the pending yeses
=========  ==================================  ==================================

A confirmed caller is not yet a *supported* one. The simulator's task rule
(:mod:`mapfocus.sim.support`) lets an item move only once the mate has
declared its support by a message of its own -- its first ``heartbeat`` --
and the confirm takes a radio latency to reach the mate, which answers on its
next tick: a leader that drove as soon as it confirmed would try what the
world refuses. :attr:`Caller.supported` turns true when the caller *hears*
that heartbeat, so by then the world, which read it off the air when it was
sent, has it too; ``wait_for_mate`` waits for it.

Volunteer states
----------------
===========  ==================================  ================================
state        event                               next state; what it sends
===========  ==================================  ================================
FREE         ``consider(call)``: a new call      CONSIDERING
             (not its own, newer than any it
             answered from that caller)
CONSIDERING  ``consider(call)``: another new     CONSIDERING (nothing was
             call                                promised yet)
CONSIDERING  ``answer(now, yes=True, utility)``  WAITING; ``answer_yes``
CONSIDERING  ``answer(now, yes=False)``          FREE; ``answer_no``
CONSIDERING  ``poll``: ``call_timeout`` elapsed  FREE (the call is over)
WAITING      ``confirm`` addressed to it, for    COMMITTED (partner = the caller)
             its call, from its caller
WAITING      ``dismiss`` or ``release`` of its   FREE
             call
WAITING      ``poll``: ``confirm_timeout``       FREE (impatience)
             elapsed
WAITING      a newer ``help_call`` from its      FREE (its release or dismiss was
             caller                              lost)
COMMITTED    any message of the call from the    COMMITTED; the leader was heard
             leader                              now
COMMITTED    ``poll``: a ``heartbeat`` period    COMMITTED; ``heartbeat`` to the
             elapsed                             leader
COMMITTED    ``release`` from the leader         FREE
COMMITTED    a newer ``help_call`` from the      FREE (the leader moved on; its
             leader                              release was lost)
COMMITTED    ``poll``: the leader silent for     FREE (back to searching);
             more than ``mate_lost``             ``release`` to the leader
any          a ``confirm`` to it that it does    unchanged; ``release`` back to
             not accept (too late, or not its    the sender
             call)
any          ``quit(now)``                       FREE; ``release`` to the caller
                                                 if it had answered yes
===========  ==================================  ================================

The invariant, and why it holds
-------------------------------
**For any call id, at most one confirm is ever sent, so at most one robot is
ever COMMITTED to that call** -- with message loss, reordering, duplicated
deliveries, and robots whose maps disagree.

*Proof.* Only a :class:`Caller` creates a ``confirm``, and only in the
transition CALLING -> CONFIRMED, which it takes for its *current* call id. A
call id ``r/n`` is current from the moment ``call``/``poll`` creates it
until the next one is created; ``n`` only grows, so an id is created once,
and CALLING is entered with it once. (A real robot must not reuse ids across
restarts: persist the counter, or put a boot id in the robot id.) No
transition leads from CONFIRMED, BACKOFF or IDLE back to CALLING with the
same id (each re-call makes a new id). So the transition -- and its confirm
-- happens at most once per id. The channel may drop, reorder or duplicate
that confirm, but not forge or readdress one: every copy names the same
single addressee. A :class:`Volunteer` becomes COMMITTED to a call only on a
confirm *addressed to it* (a broadcast confirm is refused) for the call it
is WAITING on, so only that addressee can ever be COMMITTED to the call;
duplicates find it already COMMITTED and change nothing. What each robot saw
of the world (its focused map) enters only into *whether* and *how well* it
answers, never into who is confirmed: that is the caller's single decision. ∎

Liveness comes from impatience: a volunteer that is never confirmed is FREE
again ``confirm_timeout`` after answering; a caller nobody answers calls
again after ``call_timeout`` with a new id; partners that stop hearing each
other for ``mate_lost`` seconds both go back (the supporter to searching,
the leader to calling).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, Final

from mapfocus.errors import MapFocusError
from mapfocus.model.messages import Message

__all__ = [
    "ACCEPT", "CALL", "CONFIRM", "DEFAULT_TIMING", "DISMISS", "HEARTBEAT", "REFUSE",
    "RELEASE", "Caller", "CallerState", "ProtocolError", "Timing", "Volunteer",
    "VolunteerState", "call_number",
]


class ProtocolError(MapFocusError):
    """A state machine was asked for something its state does not allow."""


# The kinds of rules/messages.yaml, written once (a test checks they are declared there).
CALL: Final = "help_call"
ACCEPT: Final = "answer_yes"
REFUSE: Final = "answer_no"
CONFIRM: Final = "confirm"
DISMISS: Final = "dismiss"
RELEASE: Final = "release"
HEARTBEAT: Final = "heartbeat"


def call_number(call_id: object) -> int | None:
    """The ``n`` of a call id ``"<caller>/<n>"`` (None if it is not one).

    >>> call_number("r1/12"), call_number("team/a/3"), call_number("r1"), call_number(7)
    (12, 3, None, None)
    """
    if type(call_id) is str:
        return _number_of(call_id)
    if not isinstance(call_id, str):
        return None
    return _parsed_number(call_id)


def _parsed_number(call_id: str) -> int | None:
    _, sep, n = call_id.rpartition("/")
    return int(n) if sep and n.isdigit() else None


# Volunteers check every open call's number on every tick: parse each id once.
_number_of = functools.lru_cache(maxsize=1 << 12)(_parsed_number)


@dataclass(frozen=True)
class Timing:
    """The handshake's time constants (s).

    * ``answer_window``: how long a caller collects answers before choosing;
    * ``call_timeout``: a caller with no yes by then calls again (new id);
      also how long a volunteer considers a call before dropping it;
    * ``confirm_timeout``: a volunteer that answered yes and has no confirm
      by then is FREE again. Choose it above ``answer_window`` plus two
      message latencies, or volunteers give up on calls about to confirm;
    * ``mate_lost``: partners that hear nothing from each other for longer
      part ways; above ``heartbeat`` plus the latency, or they always part;
    * ``heartbeat``: how often partners tell each other they are there;
    * ``recall_delay``: how long a caller whose mate was lost waits before
      calling again.
    """

    answer_window: float = 0.5
    call_timeout: float = 2.0
    confirm_timeout: float = 2.0
    mate_lost: float = 2.0
    heartbeat: float = 0.5
    recall_delay: float = 0.5

    def __post_init__(self) -> None:
        for name in ("answer_window", "call_timeout", "confirm_timeout", "mate_lost",
                     "heartbeat", "recall_delay"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ProtocolError(f"timing {name} must be a finite number >= 0, not {value!r}")
        if self.answer_window > self.call_timeout:
            raise ProtocolError("answer_window must not exceed call_timeout")
        if self.confirm_timeout <= self.answer_window:
            raise ProtocolError("confirm_timeout must exceed answer_window")
        if self.mate_lost <= self.heartbeat:
            raise ProtocolError("mate_lost must exceed the heartbeat period")


DEFAULT_TIMING: Final = Timing()


class CallerState(StrEnum):
    """Where a :class:`Caller` is in the handshake (see the module's table)."""

    IDLE = "idle"
    CALLING = "calling"
    CONFIRMED = "confirmed"
    BACKOFF = "backoff"


class VolunteerState(StrEnum):
    """Where a :class:`Volunteer` is in the handshake (see the module's table)."""

    FREE = "free"
    CONSIDERING = "considering"
    WAITING = "waiting"
    COMMITTED = "committed"


# Module constants: on Python 3.11 an enum member read through its class
# (``CallerState.CALLING``) costs ~0.15 us, a module global a twentieth; the
# machines read their state several times per tick of every robot.
_IDLE, _CALLING, _CONFIRMED, _BACKOFF = (CallerState.IDLE, CallerState.CALLING,
                                         CallerState.CONFIRMED, CallerState.BACKOFF)
_FREE, _CONSIDERING, _WAITING, _COMMITTED = (VolunteerState.FREE, VolunteerState.CONSIDERING,
                                             VolunteerState.WAITING, VolunteerState.COMMITTED)
_BUSY = (_WAITING, _COMMITTED)


#: Times are floats (a simulated clock is ``tick * dt``): a deadline that falls
#: on a tick must fire on that tick, not one tick late by a rounding error.
_EPS = 1e-9


def _reached(elapsed: float, limit: float) -> bool:
    return elapsed >= limit - _EPS


def _exceeded(elapsed: float, limit: float) -> bool:
    return elapsed > limit + _EPS


def _utility(value: Any) -> float:
    """An answer's utility as a rankable float (junk and NaN rank last)."""
    try:
        u = float(value)
    except (TypeError, ValueError):
        return -math.inf
    return -math.inf if math.isnan(u) else u


class Caller:
    """The robot that needs a mate: calls, chooses one volunteer, keeps it.

    >>> c = Caller("r1", Timing(call_timeout=1.0))
    >>> c.call(0.0).fields["call"]
    'r1/1'
    >>> c.poll(0.5)                                  # still collecting answers
    []
    >>> [m.fields["call"] for m in c.poll(1.0)]      # nobody answered: call again
    ['r1/2']
    """

    # Slots: robots' machines are read every tick, by thousands of robots.
    __slots__ = ("_count", "_declared", "_dismissed", "_last_beat", "_last_heard", "_no",
                 "_outbox", "_since", "_yes", "call_id", "concerns",
                 "expected_answers", "mate", "position", "robot_id", "state",
                 "timing")

    def __init__(self, robot_id: str, timing: Timing = DEFAULT_TIMING, *,
                 expected_answers: int | None = None) -> None:
        self.robot_id = robot_id
        self.timing = timing
        #: Decide as soon as this many robots answered (None: wait the window).
        self.expected_answers = expected_answers
        self.state = _IDLE
        #: The current call id (kept after a call ends, for the record).
        self.call_id: str | None = None
        #: The confirmed volunteer (CONFIRMED only).
        self.mate: str | None = None
        #: What the next calls are about (the held item and where help is needed).
        self.concerns: str | None = None
        self.position: tuple[float, float] | None = None
        self._count = 0
        self._since = 0.0  # when the current call, backoff or partnership began
        self._yes: dict[str, float] = {}
        self._no: set[str] = set()
        self._dismissed: set[str] = set()
        self._last_heard = 0.0
        self._last_beat = 0.0
        self._declared = False  # the mate's heartbeat was heard since the confirm
        self._outbox: list[Message] = []

    @property
    def partner(self) -> str | None:
        """The mate while CONFIRMED, else None (for ``RobotState.partner``)."""
        return self.mate if self.state is _CONFIRMED else None

    @property
    def supported(self) -> bool:
        """Whether the mate has declared its support: CONFIRMED, and its
        ``heartbeat`` on this call heard since the confirm. Only then may the
        item move (the task rule counts the mate from that message on).

        >>> c = Caller("r1", Timing(answer_window=0.0))
        >>> _ = c.call(0.0)
        >>> c.on_message(Message("answer_yes", "r2", "r1", {"call": "r1/1", "utility": 1.0}), 0.0)
        >>> [m.kind for m in c.poll(0.0)], c.state.value, c.supported
        (['confirm'], 'confirmed', False)
        >>> c.on_message(Message("heartbeat", "r2", "r1", {"call": "r1/1"}), 0.1)
        >>> c.supported
        True
        """
        return self._declared and self.state is _CONFIRMED

    @property
    def answers(self) -> dict[str, float]:
        """The yes-sayers of the current call and their utilities."""
        return dict(self._yes)

    def call(self, now: float, *, concerns: str | None = None,
             position: tuple[float, float] | None = None) -> Message:
        """Start a new call (from any state but CONFIRMED); the ``help_call``."""
        if self.state is _CONFIRMED:
            raise ProtocolError(f"{self.robot_id} has a mate already: finish() first")
        if concerns is not None:
            self.concerns = concerns
        if position is not None:
            self.position = position
        return self._new_call(now)

    def on_message(self, msg: Message, now: float) -> None:
        """Take in a received message; what to send comes out of :meth:`poll`."""
        if msg.sender == self.robot_id or not msg.is_for(self.robot_id):
            return
        if self.call_id is None or msg.fields.get("call") != self.call_id:
            return  # stale: an answer to a call that is over
        if self.state is _CALLING:
            self._collect(msg)
        elif self.state is _CONFIRMED:
            self._partnered(msg, now)

    def poll(self, now: float) -> list[Message]:
        """Messages due at ``now``: decisions, re-calls, heartbeats, releases."""
        out, self._outbox = self._outbox, []
        if self.state is _CALLING:
            out += self._poll_calling(now)
        elif self.state is _CONFIRMED:
            out += self._poll_confirmed(now)
        elif self.state is _BACKOFF and _reached(now - self._since,
                                                            self.timing.recall_delay):
            out.append(self._new_call(now))
        return out

    def quiet(self) -> bool:
        """Whether :meth:`poll` would send nothing and change nothing now (IDLE,
        nothing queued): a robot that is not calling can skip it.

        >>> c = Caller("r1"); c.quiet(), c.poll(0.0)
        (True, [])
        >>> _ = c.call(0.0); c.quiet()
        False
        """
        return self.state is _IDLE and not self._outbox

    def finish(self, now: float) -> list[Message]:
        """End the call (item delivered or dropped): IDLE; tell whoever waits."""
        out, self._outbox = self._outbox, []
        if self.state is _CONFIRMED and self.mate is not None:
            out.append(self._to(self.mate, RELEASE, now))
        elif self.state is _CALLING:
            out += [self._to(v, DISMISS, now) for v in sorted(self._yes)]
        self.state, self.mate = _IDLE, None
        return out

    # -- transitions ---------------------------------------------------------------
    def _new_call(self, now: float) -> Message:
        self._count += 1
        self.call_id = f"{self.robot_id}/{self._count}"
        self.state, self.mate, self._since = _CALLING, None, now
        self._yes, self._no, self._dismissed = {}, set(), set()
        fields = {"call": self.call_id, "concerns": self.concerns, "position": self.position}
        return Message(CALL, self.robot_id, None, fields, sent_at=now)

    def _collect(self, msg: Message) -> None:
        who = msg.sender
        if who in self._yes or who in self._no:
            return  # a duplicate, or a change of mind: the first answer counts
        if msg.kind == ACCEPT:
            self._yes[who] = _utility(msg.fields.get("utility"))
        elif msg.kind == REFUSE:
            self._no.add(who)

    def _partnered(self, msg: Message, now: float) -> None:
        who = msg.sender
        if who == self.mate:
            self._last_heard = now
            if msg.kind == RELEASE:  # the mate gave up (or was never ours)
                self._back_off(now)
            elif msg.kind == HEARTBEAT:  # its declaration of support (a late yes is none)
                self._declared = True
        elif msg.kind == ACCEPT and who not in self._dismissed:
            self._dismissed.add(who)  # a late yes: free it at once
            self._outbox.append(self._to(who, DISMISS, now))

    def _poll_calling(self, now: float) -> list[Message]:
        elapsed = now - self._since
        everyone = (self.expected_answers is not None
                    and len(self._yes) + len(self._no) >= self.expected_answers)
        if self._yes and (_reached(elapsed, self.timing.answer_window) or everyone):
            return self._confirm(now)
        if _reached(elapsed, self.timing.call_timeout):
            return [self._new_call(now)]  # nobody said yes: a new call, a new id
        return []

    def _confirm(self, now: float) -> list[Message]:
        # The only place a confirm is made: CALLING -> CONFIRMED, once per call id.
        mate = min(self._yes, key=lambda v: (-self._yes[v], v))
        self.state, self.mate, self._since = _CONFIRMED, mate, now
        self._last_heard = self._last_beat = now
        self._declared = False
        others = sorted(v for v in self._yes if v != mate)
        self._dismissed = set(others)
        confirm = self._to(mate, CONFIRM, now, concerns=self.concerns)
        return [confirm] + [self._to(v, DISMISS, now) for v in others]

    def _poll_confirmed(self, now: float) -> list[Message]:
        assert self.mate is not None
        if _exceeded(now - self._last_heard, self.timing.mate_lost):
            release = self._to(self.mate, RELEASE, now)
            self._back_off(now)
            return [release]
        if _reached(now - self._last_beat, self.timing.heartbeat):
            self._last_beat = now
            return [self._to(self.mate, HEARTBEAT, now)]
        return []

    def _back_off(self, now: float) -> None:
        self.state, self.mate, self._since = _BACKOFF, None, now

    def _to(self, robot: str, kind: str, now: float, **fields: Any) -> Message:
        return Message(kind, self.robot_id, robot, {"call": self.call_id, **fields}, sent_at=now)


class Volunteer:
    """A robot that could support: answers calls, waits for a confirm, follows.

    >>> v = Volunteer("r2", Timing(confirm_timeout=1.0))
    >>> v.consider(Message("help_call", "r1", fields={"call": "r1/1"}), 0.0)
    True
    >>> v.answer(0.0, yes=True, utility=2.0).kind, v.state.value
    ('answer_yes', 'waiting')
    >>> v.poll(0.9), v.state.value
    ([], 'waiting')
    >>> v.poll(1.0), v.state.value                   # the confirm never came
    ([], 'free')
    """

    # Slots: robots' machines are read every tick, by thousands of robots.
    __slots__ = ("_answered", "_calls", "_last_beat", "_last_heard", "_outbox",
                 "_since", "call_id", "concerns", "leader", "position", "robot_id",
                 "state", "timing")

    def __init__(self, robot_id: str, timing: Timing = DEFAULT_TIMING) -> None:
        self.robot_id = robot_id
        self.timing = timing
        self.state = _FREE
        #: The call considered, answered or committed to (None when FREE).
        self.call_id: str | None = None
        #: The caller of that call: the leader once COMMITTED.
        self.leader: str | None = None
        self.concerns: str | None = None
        self.position: tuple[float, float] | None = None
        self._since = 0.0
        self._answered: dict[str, int] = {}  # caller -> newest call number answered
        self._calls: dict[str, tuple[Message, float]] = {}  # caller -> newest call, when
        self._last_heard = 0.0
        self._last_beat = -math.inf
        self._outbox: list[Message] = []

    @property
    def partner(self) -> str | None:
        """The leader while COMMITTED, else None (for ``RobotState.partner``)."""
        return self.leader if self.state is _COMMITTED else None

    def open_calls(self, now: float) -> list[Message]:
        """Calls heard within ``call_timeout`` and not answered yet, by caller id
        (the options of the game in :mod:`mapfocus.lang.game`)."""
        # Every call ever heard is kept (a newer one replaces its caller's):
        # filter them first, and sort only the few still open.
        timeout = self.timing.call_timeout
        fresh = [(caller, msg) for caller, (msg, heard) in self._calls.items()
                 if now - heard < timeout and not self._stale(msg)]
        fresh.sort(key=lambda pair: pair[0])
        return [msg for _caller, msg in fresh]

    def consider(self, call_msg: Message, now: float) -> bool:
        """Take ``call_msg`` under consideration; False if it cannot be answered
        (not a call, its own, stale, already answered, or busy with another)."""
        if call_msg.kind != CALL or call_msg.sender == self.robot_id:
            return False
        if self.state in _BUSY:
            return False  # at most one call at a time
        if self._stale(call_msg):
            return False
        fields = call_msg.fields
        self.state, self._since = _CONSIDERING, now
        self.call_id, self.leader = fields["call"], call_msg.sender
        self.concerns, self.position = fields.get("concerns"), fields.get("position")
        return True

    def answer(self, now: float, yes: bool, utility: float = 0.0) -> Message:
        """Answer the call under consideration (the decision comes from the game)."""
        if self.state is not _CONSIDERING or self.leader is None:
            raise ProtocolError(f"{self.robot_id} is considering no call")
        leader, call_id = self.leader, self.call_id
        self._answered[leader] = call_number(call_id) or 0
        if yes:
            self.state, self._since = _WAITING, now
            return Message(ACCEPT, self.robot_id, leader,
                           {"call": call_id, "utility": float(utility)}, sent_at=now)
        self._free()
        return Message(REFUSE, self.robot_id, leader, {"call": call_id}, sent_at=now)

    def on_message(self, msg: Message, now: float) -> None:
        """Take in a received message; what to send comes out of :meth:`poll`."""
        if msg.sender == self.robot_id or not msg.is_for(self.robot_id):
            return
        if msg.kind == CALL:
            self._heard_call(msg, now)
        elif msg.kind == CONFIRM:
            self._confirmed(msg, now)
        elif msg.sender == self.leader and msg.fields.get("call") == self.call_id:
            self._from_leader(msg, now)

    def poll(self, now: float) -> list[Message]:
        """Messages due at ``now`` (heartbeats, releases); applies the timeouts."""
        out, self._outbox = self._outbox, []
        elapsed, t = now - self._since, self.timing
        if self.state is _CONSIDERING and _reached(elapsed, t.call_timeout):
            self._free()
        elif self.state is _WAITING and _reached(elapsed, t.confirm_timeout):
            self._free()  # impatience: nobody waits forever
        elif self.state is _COMMITTED:
            out += self._poll_committed(now)
        return out

    def quiet(self, now: float) -> bool:
        """Whether :meth:`poll` at ``now`` would send nothing and change nothing:
        FREE, or WAITING before the confirm's timeout, with nothing queued.

        >>> v = Volunteer("r2", Timing(confirm_timeout=1.0)); v.quiet(0.0)
        True
        >>> _ = v.consider(Message("help_call", "r1", fields={"call": "r1/1"}), 0.0)
        >>> v.quiet(0.0)                                 # considering: poll applies a timeout
        False
        >>> _ = v.answer(0.0, yes=True); v.quiet(0.9), v.quiet(1.0)
        (True, False)
        """
        if self._outbox:
            return False
        state = self.state
        return state is _FREE or (state is _WAITING and not _reached(
            now - self._since, self.timing.confirm_timeout))

    def quit(self, now: float) -> list[Message]:
        """Give up whatever it is doing: FREE; a leader or caller is told."""
        out, self._outbox = self._outbox, []
        if self.state in _BUSY:
            out.append(self._to_leader(RELEASE, now))
        self._free()
        return out

    # -- transitions ---------------------------------------------------------------
    def _stale(self, call_msg: Message) -> bool:
        n = call_number(call_msg.fields.get("call"))
        return n is None or n <= self._answered.get(call_msg.sender, 0)

    def _heard_call(self, msg: Message, now: float) -> None:
        known = self._calls.get(msg.sender)
        n = call_number(msg.fields.get("call")) or 0
        if known is None or n > (call_number(known[0].fields.get("call")) or 0):
            self._calls[msg.sender] = (msg, now)
        busy = self.state in _BUSY
        if busy and msg.sender == self.leader and n > (call_number(self.call_id) or 0):
            # A caller never calls while it has a mate: its newer call means our
            # partnership (or our answered call) is over, and its release was lost.
            self._free()

    def _confirmed(self, msg: Message, now: float) -> None:
        call_id = msg.fields.get("call")
        if msg.addressee != self.robot_id:
            return  # only a confirm addressed to me can make me a mate
        if self.state is _WAITING and (call_id, msg.sender) == (
                self.call_id, self.leader):
            self.state, self._since = _COMMITTED, now
            self._last_heard, self._last_beat = now, -math.inf
        elif self.state is _COMMITTED and call_id == self.call_id:
            self._last_heard = now  # a duplicate
        else:
            # Too late (I gave up) or not mine: say so, so the caller calls again.
            self._outbox.append(Message(RELEASE, self.robot_id, msg.sender,
                                        {"call": call_id}, sent_at=now))

    def _from_leader(self, msg: Message, now: float) -> None:
        if self.state is _COMMITTED:
            self._last_heard = now
            if msg.kind == RELEASE:
                self._free()
        elif self.state is _WAITING and msg.kind in (DISMISS, RELEASE):
            self._free()

    def _poll_committed(self, now: float) -> list[Message]:
        if _exceeded(now - self._last_heard, self.timing.mate_lost):
            release = self._to_leader(RELEASE, now)
            self._free()  # the leader went silent: back to searching
            return [release]
        if _reached(now - self._last_beat, self.timing.heartbeat):
            self._last_beat = now
            return [self._to_leader(HEARTBEAT, now)]
        return []

    def _free(self) -> None:
        self.state, self.call_id, self.leader = _FREE, None, None
        self.concerns = self.position = None

    def _to_leader(self, kind: str, now: float) -> Message:
        assert self.leader is not None
        return Message(kind, self.robot_id, self.leader, {"call": self.call_id}, sent_at=now)
