"""The communication device: broadcast and unicast with range, latency, loss
and bandwidth, as the simulator models it.

Each robot's device keeps a queue of messages handed to it; every step it
transmits as many as its bandwidth allows (a token bucket of ``bandwidth``
messages per second, one message of burst per robot), in the order given. A
transmitted message goes to every other robot (broadcast) or to its
addressee (unicast); each delivery is checked against the range at
transmission time, lost with probability ``loss``, and otherwise delivered
``latency`` seconds later (at least one step), in transmission order. All
draws come from one seeded generator, in robot-id and receiver-id order.

>>> radio = Radio(RadioSpec(latency=0.1), dt=0.05, rng=np.random.default_rng(0))
>>> radio.submit(Message("hello", "r0", None, sent_at=0.0, seq=1))
>>> out = radio.transmit(1, {"r0": (0.0, 0.0), "r1": (5.0, 0.0)})
>>> out[0]
'send r0#1 hello to *'
>>> radio.due(2), [(r, m.key) for r, m in radio.due(3)]     # 0.1 s = 2 steps later
([], [('r1', 'r0#1')])

:class:`FastRadio` is the same radio with a broadcast's range test done in
numpy for all receivers at once (the simulator's fast engine).

:class:`BackgroundTraffic` is the air's other users: broadcasts from devices
outside the team (a scenario's ``background_traffic:``), put on the radio's
deliveries as the team's are.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping

import numpy as np

from mapfocus.lang.scenario import BackgroundTrafficSpec, RadioSpec
from mapfocus.model.messages import Message

__all__ = ["BACKGROUND_PREFIX", "BackgroundTraffic", "FastRadio", "Radio"]

#: Background senders are ``bg:<k>``: the colon keeps them apart from every
#: robot id a scenario may declare (``[A-Za-z_][A-Za-z0-9_-]*``).
BACKGROUND_PREFIX = "bg:"


class Radio:
    """All robots' communication devices and the air between them."""

    def __init__(self, spec: RadioSpec, *, dt: float, rng: np.random.Generator) -> None:
        self.spec, self.dt, self.rng = spec, dt, rng
        self.latency_ticks = max(1, math.ceil(spec.latency / dt - 1e-9))
        self._queues: dict[str, deque[Message]] = {}
        self._tokens: dict[str, float] = {}
        self._in_flight: dict[int, list[tuple[str, Message]]] = {}
        self.sent = 0          # messages transmitted
        self.deliveries = 0    # (message, receiver) deliveries made
        self.lost = 0          # deliveries lost (range or loss)
        #: Senders whose device sends nothing now (a fault), with the reason
        #: the trace gives: what they hand it is lost when it would go out.
        self.mute: Mapping[str, str] = {}
        #: The faults on links (:meth:`~mapfocus.sim.faults.FaultSchedule.link`):
        #: each delivery's loss reason or extra steps; None: no such faults.
        self.links: Callable[[str, str], tuple[str | None, tuple[int, ...]]] | None = None

    def submit(self, message: Message) -> None:
        """Queue ``message`` on its sender's device (non-blocking)."""
        self._queues.setdefault(message.sender, deque()).append(message)

    def queued(self, robot_id: str) -> int:
        return len(self._queues.get(robot_id, ()))

    def transmit(self, tick: int, positions: dict[str, tuple[float, float]], *,
                 on_send: Callable[[Message], None] | None = None) -> list[str]:
        """Send what each device's bandwidth allows at ``tick`` (``on_send`` sees
        each message as it goes on the air); the events."""
        events: list[str] = []
        mute = self.mute
        for sender in sorted(self._queues):
            queue = self._queues[sender]
            if mute and sender in mute:
                events += self._silenced(queue, mute[sender])
                continue
            self._refill(sender)
            while queue and self._spend(sender):
                msg = queue.popleft()
                if on_send is not None:
                    on_send(msg)
                events += self._send(msg, tick, positions)
        return events

    def _silenced(self, queue: deque[Message], reason: str) -> list[str]:
        """A muted device's queue, lost (not on the air: no one hears it)."""
        events = []
        while queue:
            msg = queue.popleft()
            self.lost += 1
            to = "*" if msg.broadcast else str(msg.addressee)
            events.append(f"lose {msg.key} -> {to} ({reason})")
        return events

    def _arrive(self, receiver: str, msg: Message, tick: int, events: list[str]) -> None:
        """Put one delivery in flight, through the link faults if any."""
        due = tick + self.latency_ticks
        if self.links is None:
            self._in_flight.setdefault(due, []).append((receiver, msg))
            return
        reason, extras = self.links(msg.sender, receiver)
        if reason is not None:
            self.lost += 1
            events.append(f"lose {msg.key} -> {receiver} ({reason})")
            return
        if len(extras) > 1:
            events.append(f"duplicate {msg.key} -> {receiver}")
        for extra in extras:
            self._in_flight.setdefault(due + extra, []).append((receiver, msg))

    def put_in_flight(self, receiver: str, msg: Message, tick: int) -> None:
        """One delivery of a message from outside the team, sent at ``tick``:
        due after the latency, as the team's are (no link faults: those are
        between team robots)."""
        self._in_flight.setdefault(tick + self.latency_ticks, []).append((receiver, msg))

    def due(self, tick: int) -> list[tuple[str, Message]]:
        """The deliveries arriving at ``tick``: (receiver, message), in order."""
        out = self._in_flight.pop(tick, [])
        self.deliveries += len(out)
        return out

    def _refill(self, sender: str) -> None:
        """One step's worth of tokens (at most one message of burst)."""
        if self.spec.bandwidth is not None:
            self._tokens[sender] = min(1.0, self._tokens.get(sender, 1.0)
                                       + self.spec.bandwidth * self.dt)

    def _spend(self, sender: str) -> bool:
        if self.spec.bandwidth is None:
            return True
        if self._tokens[sender] < 1.0 - 1e-9:
            return False
        self._tokens[sender] -= 1.0
        return True

    def _send(self, msg: Message, tick: int,
              positions: dict[str, tuple[float, float]]) -> list[str]:
        to = "*" if msg.broadcast else str(msg.addressee)
        events = [f"send {msg.key} {msg.kind} to {to}"]
        self.sent += 1
        if msg.broadcast:
            receivers = [r for r in sorted(positions) if r != msg.sender]
        elif msg.addressee in positions and msg.addressee != msg.sender:
            receivers = [str(msg.addressee)]
        else:
            self.lost += 1
            return [*events, f"lose {msg.key} -> {to} (no such robot)"]
        sx, sy = positions[msg.sender]
        for r in receivers:
            rx, ry = positions[r]
            if self.spec.range is not None and math.hypot(rx - sx, ry - sy) > self.spec.range:
                self.lost += 1
                events.append(f"lose {msg.key} -> {r} (range)")
            elif self.spec.loss > 0 and self.rng.random() < self.spec.loss:
                self.lost += 1
                events.append(f"lose {msg.key} -> {r} (loss)")
            else:
                self._arrive(r, msg, tick, events)
        return events


class FastRadio(Radio):
    """:class:`Radio`, with a broadcast's receivers tested against the range in numpy.

    The reference sorts the robots and computes ``math.hypot`` for every
    receiver of every message, in Python. Here the sorted ids and their
    positions are made once per :meth:`transmit` (once per step), and a
    broadcast's squared distances are computed for all receivers at once;
    a receiver clearly inside or clearly outside (by a margin of a billionth
    of the range, far above rounding) is decided by them, one near the
    boundary by the reference's own ``math.hypot`` test. What follows is
    the reference's: the same events in receiver order (a ``lose ...
    (range)`` for each receiver out of range: the trace names them all), the
    same loss draws for the receivers in range, in order, the same
    deliveries.

    >>> spec = RadioSpec(latency=0.1, range=3.0)
    >>> where = {"r0": (0.0, 0.0), "r1": (2.0, 0.0), "r2": (3.0, 0.0), "r3": (4.0, 0.0)}
    >>> runs = []
    >>> for cls in (Radio, FastRadio):
    ...     radio = cls(spec, dt=0.05, rng=np.random.default_rng(0))
    ...     radio.submit(Message("hello", "r0", None, sent_at=0.0, seq=1))
    ...     runs.append((radio.transmit(1, where), [(r, m.key) for r, m in radio.due(3)]))
    >>> runs[0] == runs[1], runs[1][0][1:]
    (True, ['lose r0#1 -> r3 (range)'])
    """

    def __init__(self, spec: RadioSpec, *, dt: float, rng: np.random.Generator) -> None:
        super().__init__(spec, dt=dt, rng=rng)
        self._seen: dict[str, tuple[float, float]] | None = None
        self._ids: list[str] = []
        self._rank: dict[str, int] = {}
        self._x = np.zeros(0)
        self._y = np.zeros(0)

    def transmit(self, tick: int, positions: dict[str, tuple[float, float]], *,
                 on_send: Callable[[Message], None] | None = None) -> list[str]:
        self._seen = None  # positions are indexed afresh at each call (see _index)
        return super().transmit(tick, positions, on_send=on_send)

    def _index(self, positions: dict[str, tuple[float, float]]) -> None:
        """Sorted ids and positions of this call's mapping (made at its first broadcast)."""
        if positions is self._seen:
            return
        self._seen = positions
        self._ids = sorted(positions)
        self._rank = {r: k for k, r in enumerate(self._ids)}
        xy = np.array([positions[r] for r in self._ids], dtype=np.float64).reshape(-1, 2)
        self._x, self._y = xy[:, 0], xy[:, 1]

    def _send(self, msg: Message, tick: int,
              positions: dict[str, tuple[float, float]]) -> list[str]:
        reach = self.spec.range
        if not msg.broadcast or reach is None or msg.sender not in positions or (
                self.links is not None):  # link faults: the reference's order of draws
            return super()._send(msg, tick, positions)
        self._index(positions)
        events = [f"send {msg.key} {msg.kind} to *"]
        self.sent += 1
        sx, sy = positions[msg.sender]
        dx, dy = self._x - sx, self._y - sy          # the reference's rx - sx, ry - sy
        d2 = dx * dx + dy * dy
        out = d2 > (reach * (1 + 1e-9)) ** 2
        unsure = np.flatnonzero(~out & (d2 >= (reach * (1 - 1e-9)) ** 2)).tolist()
        far: list[bool | None] = list(out.tolist())
        for k in unsure:  # near the boundary: the reference's own test
            far[k] = math.hypot(float(dx[k]), float(dy[k])) > reach
        far[self._rank[msg.sender]] = None  # not a receiver
        ids, loss, key = self._ids, self.spec.loss, msg.key
        arrive: list[tuple[str, Message]] = []
        if loss <= 0:  # no draws: the range decides alone
            lost = [r for r, f in zip(ids, far, strict=True) if f]
            self.lost += len(lost)
            events += [f"lose {key} -> {r} (range)" for r in lost]
            arrive = [(r, msg) for r, f in zip(ids, far, strict=True) if f is False]
        else:
            for r, f in zip(ids, far, strict=True):
                if f is None:
                    continue
                if f:
                    self.lost += 1
                    events.append(f"lose {key} -> {r} (range)")
                elif self.rng.random() < loss:
                    self.lost += 1
                    events.append(f"lose {key} -> {r} (loss)")
                else:
                    arrive.append((r, msg))
        if arrive:
            self._in_flight.setdefault(tick + self.latency_ticks, []).extend(arrive)
        return events


class BackgroundTraffic:
    """Broadcasts from outside the team, at ``spec.rate`` messages per second.

    Every step, the number of messages sent is drawn from a Poisson law of
    mean ``rate * dt`` (a Poisson process seen a step at a time); each comes
    from one of ``spec.senders`` outside devices (``bg:<k>``, numbered on
    its own), from a point drawn uniformly in the ``width`` x ``height``
    arena, and carries no field (nothing a behaviour reads, no sender
    position). It reaches every robot within the radio's range of that
    point, each delivery lost with the radio's ``loss``, and arrives after
    its latency through :meth:`Radio.put_in_flight`: the receiving robot's
    radio sensor makes it a communication object located EveryWhere, as
    any message. Every draw comes from ``rng``, a generator of its own (the
    team's radio draws, and so its losses, are those of a run without), in
    receiver-id order; both engines run this same code.

    >>> radio = Radio(RadioSpec(range=3.0), dt=0.05, rng=np.random.default_rng(0))
    >>> bg = BackgroundTraffic(BackgroundTrafficSpec(rate=100.0), dt=0.05, width=10.0,
    ...                        height=10.0, rng=np.random.default_rng(1))
    >>> events = bg.transmit(1, {"r0": (1.0, 1.0), "r1": (9.0, 9.0)}, radio, 0.05)
    >>> bg.sent, events[0]
    (7, 'send bg:5#1 chatter to *')
    """

    def __init__(self, spec: BackgroundTrafficSpec, *, dt: float, width: float, height: float,
                 rng: np.random.Generator) -> None:
        self.spec, self.dt, self.width, self.height, self.rng = spec, dt, width, height, rng
        self.mean = spec.rate * dt
        self._seq = [0] * spec.senders
        self.sent = 0        # background messages sent
        self.deliveries = 0  # put in flight (a receiver stopped or deaf still loses it)
        self.lost = 0        # lost to range or loss

    def transmit(self, tick: int, positions: Mapping[str, tuple[float, float]], radio: Radio,
                 now: float) -> list[str]:
        """This step's background messages, sent at ``now``: their events."""
        rng = self.rng
        count = int(rng.poisson(self.mean))
        if count == 0:
            return []
        reach, loss = radio.spec.range, radio.spec.loss
        receivers = sorted(positions)
        events: list[str] = []
        for _ in range(count):
            k = int(rng.integers(self.spec.senders))
            x, y = float(rng.uniform(0.0, self.width)), float(rng.uniform(0.0, self.height))
            self._seq[k] += 1
            msg = Message(self.spec.kind, f"{BACKGROUND_PREFIX}{k}", None, {}, now,
                          self._seq[k])
            self.sent += 1
            events.append(f"send {msg.key} {msg.kind} to *")
            for r in receivers:
                rx, ry = positions[r]
                if reach is not None and math.hypot(rx - x, ry - y) > reach:
                    self.lost += 1
                    events.append(f"lose {msg.key} -> {r} (range)")
                elif loss > 0 and rng.random() < loss:
                    self.lost += 1
                    events.append(f"lose {msg.key} -> {r} (loss)")
                else:
                    self.deliveries += 1
                    radio.put_in_flight(r, msg, tick)
        return events
