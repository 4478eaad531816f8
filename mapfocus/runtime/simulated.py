"""A deterministic, multi-rate runtime on simulated time.

Each sensor acquires every ``period`` seconds and needs ``latency`` seconds
to interpret what it read; each periodic entity steps every ``period``
seconds. :class:`SimulatedRuntime` plays these out as discrete events, so a
fast laser keeps updating the world model while a slow camera is still
interpreting its frame -- the parallelism of section 3.1 -- and the same
inputs always give the same :attr:`~SimulatedRuntime.trace`.

What one acquisition does:

1. at ``t`` the runtime calls ``read(t)``; a None reading ends it there;
2. still at ``t``, ``interpret(reading, snapshot, t)`` computes the
   operations against the world model *as it is at t*;
3. at ``t + latency`` the operations are applied, and only then do other
   modules see them. Until then the sensor is busy, and the acquisitions
   that fall due meanwhile are dropped, as a frame grabber drops frames.

>>> from mapfocus.model.modeler import Upsert, WorldModeler
>>> from mapfocus.model.worldobject import WorldObject
>>> class Beacon:
...     '''Senses one object per reading; interpreting takes ``latency`` s.'''
...     def __init__(self, name, period, latency):
...         self.name, self.period, self.latency = name, period, latency
...     def read(self, t):
...         return t
...     def interpret(self, reading, world, t):
...         return [Upsert(WorldObject(self.name, "obstacle", timestamp=reading))]
>>> wm = WorldModeler()
>>> rt = SimulatedRuntime(wm, [Beacon("laser", 0.01, 0.001), Beacon("camera", 0.02, 0.025)])
>>> rt.run_for(0.03)
>>> for event in rt.trace:
...     print(event)
0.000 acquire laser
0.000 acquire camera
0.001 apply   laser v1
0.010 acquire laser
0.011 apply   laser v2
0.020 acquire laser
0.020 drop    camera (busy until 0.025)
0.021 apply   laser v3
0.025 apply   camera v4

The camera's object became visible at 0.025, but it describes the frame it
grabbed at 0.0:

>>> wm.view.get("camera").timestamp
0.0
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Literal, TypeAlias

from mapfocus.model.modeler import Op, SensorProcessor, WorldModeler
from mapfocus.runtime.base import PeriodicEntity, ScheduleError, _check_timing, _phase

__all__ = ["Event", "EventKind", "SimulatedRuntime"]

EventKind: TypeAlias = Literal["acquire", "apply", "drop", "step"]

_NS_PER_S = 1_000_000_000

# Rank of an event among those due at the same instant: work that finishes at
# t is visible to acquisitions at t, and both are visible to entities at t.
_APPLY, _ACQUIRE, _STEP = 0, 1, 2


def _to_ns(seconds: float) -> int:
    return round(seconds * _NS_PER_S)


def _to_s(ns: int) -> float:
    return ns / _NS_PER_S


@dataclass(frozen=True, slots=True)
class Event:
    """One entry of the trace: what happened, to whom, at which simulated time.

    ``version`` is the world model's version after an ``apply`` (else None);
    ``detail`` explains a ``drop`` or an empty ``acquire``.
    """

    time: float
    kind: EventKind
    name: str
    version: int | None = None
    detail: str = ""

    def __str__(self) -> str:
        text = f"{self.time:.3f} {self.kind:<7} {self.name}"
        if self.version is not None:
            text += f" v{self.version}"
        if self.detail:
            text += f" ({self.detail})"
        return text


@dataclass(order=True, slots=True)
class _Due:
    """A queue entry; the fields before ``action`` give the total order."""

    time_ns: int
    rank: int
    index: int  # registration order of the sensor or entity
    seq: int  # tie-breaker that makes every key unique
    action: Callable[[], None] = field(compare=False)


@dataclass(slots=True)
class _Clock:
    """Run k is due at ``anchor_ns + k * period_ns``: multiplied, so it never drifts."""

    anchor_ns: int
    period_ns: int
    runs: int = 0

    def next_due(self) -> int:
        due = self.anchor_ns + self.runs * self.period_ns
        self.runs += 1
        return due


@dataclass(slots=True)
class _SensorSlot:
    sensor: SensorProcessor
    index: int
    clock: _Clock
    latency_ns: int
    busy_until_ns: int | None = None


@dataclass(slots=True)
class _EntitySlot:
    entity: PeriodicEntity
    index: int
    clock: _Clock


class _EventClock:
    """What every simulated runtime shares: a clock in integer nanoseconds,
    ``run_until``/``run_for`` over its ``_run_to``, and the recorded trace."""

    _now_ns: int
    trace: list[Event]

    @property
    def now(self) -> float:
        """Current simulated time (s); during a callback, that callback's time."""
        return _to_s(self._now_ns)

    def run_until(self, t_end: float) -> None:
        """Run every event due before ``t_end``; then the clock reads ``t_end``.

        Events due exactly at ``t_end`` wait for the next run (as in SimPy),
        so ``run_for(0.5); run_for(0.5)`` is the same as ``run_for(1.0)``.
        """
        self._run_to(_to_ns(t_end))

    def run_for(self, dt: float) -> None:
        """Run for ``dt`` simulated seconds from :attr:`now`."""
        self._run_to(self._now_ns + _to_ns(dt))

    def events(self, kind: EventKind | None = None, name: str | None = None) -> list[Event]:
        """The recorded events of one ``kind`` and/or one sensor or entity ``name``."""
        return [
            e
            for e in self.trace
            if (kind is None or e.kind == kind) and (name is None or e.name == name)
        ]

    def _run_to(self, end_ns: int) -> None:
        raise NotImplementedError


class SimulatedRuntime(_EventClock):
    """Runs sensors and periodic entities on simulated time, deterministically.

    Times are kept as integer nanoseconds, so periods never drift and
    simultaneous events tie exactly. Events due at the same instant run in a
    fixed order: applies, then acquisitions, then entity steps (an entity
    stepping at ``t`` sees everything finished by ``t``); within each class,
    in registration order.

    A sensor or entity added with :meth:`add_sensor` or :meth:`add_entity`
    first runs at ``now + phase``. Exceptions raised by sensors or entities
    propagate out of :meth:`run_until`.
    """

    def __init__(
        self,
        modeler: WorldModeler,
        sensors: Sequence[SensorProcessor],
        entities: Sequence[PeriodicEntity] = (),
        *,
        start: float = 0.0,
        record: bool = True,
    ) -> None:
        self.modeler = modeler
        self.record = record
        #: Every event so far, in the order it happened (empty unless ``record``).
        self.trace: list[Event] = []
        self._now_ns = _to_ns(start)
        self._queue: list[_Due] = []
        self._seq = itertools.count()
        self._sensors: list[_SensorSlot] = []
        self._entities: list[_EntitySlot] = []
        for sensor in sensors:
            self.add_sensor(sensor)
        for entity in entities:
            self.add_entity(entity)

    def add_sensor(self, sensor: SensorProcessor) -> None:
        """Register ``sensor``; its first acquisition is at ``now + phase``.

        ``period``, ``latency`` and ``phase`` are read once, here.
        """
        _check_timing(sensor.name, sensor.period, latency=sensor.latency, phase=_phase(sensor))
        slot = _SensorSlot(
            sensor, len(self._sensors), self._clock_for(sensor), _to_ns(sensor.latency)
        )
        self._sensors.append(slot)
        self._schedule_acquire(slot)

    def add_entity(self, entity: PeriodicEntity) -> None:
        """Register ``entity``; its first step is at ``now + phase``."""
        _check_timing(entity.name, entity.period, phase=_phase(entity))
        slot = _EntitySlot(entity, len(self._entities), self._clock_for(entity))
        self._entities.append(slot)
        self._schedule_step(slot)

    # -- scheduling -------------------------------------------------------
    def _run_to(self, end_ns: int) -> None:
        if end_ns < self._now_ns:
            raise ScheduleError(f"cannot run back in time, to {_to_s(end_ns)} s from {self.now} s")
        while self._queue and self._queue[0].time_ns < end_ns:
            due = heapq.heappop(self._queue)
            self._now_ns = due.time_ns
            due.action()
        self._now_ns = end_ns

    def _clock_for(self, periodic: SensorProcessor | PeriodicEntity) -> _Clock:
        period_ns = _to_ns(periodic.period)
        if period_ns < 1:
            raise ScheduleError(f"'{periodic.name}': period {periodic.period!r} s rounds to 0 ns")
        return _Clock(self._now_ns + _to_ns(_phase(periodic)), period_ns)

    def _push(self, time_ns: int, rank: int, index: int, action: Callable[[], None]) -> None:
        heapq.heappush(self._queue, _Due(time_ns, rank, index, next(self._seq), action))

    def _schedule_acquire(self, slot: _SensorSlot) -> None:
        self._push(slot.clock.next_due(), _ACQUIRE, slot.index, partial(self._acquire, slot))

    def _schedule_step(self, slot: _EntitySlot) -> None:
        self._push(slot.clock.next_due(), _STEP, slot.index, partial(self._step, slot))

    def _log(
        self, kind: EventKind, name: str, version: int | None = None, detail: str = ""
    ) -> None:
        if self.record:
            self.trace.append(Event(self.now, kind, name, version, detail))

    # -- what events do ---------------------------------------------------
    def _acquire(self, slot: _SensorSlot) -> None:
        # The sensor's clock ticks whatever this acquisition turns out to be.
        self._schedule_acquire(slot)
        sensor, t = slot.sensor, self.now
        if slot.busy_until_ns is not None:
            self._log("drop", sensor.name, detail=f"busy until {_to_s(slot.busy_until_ns):.3f}")
            return
        reading = sensor.read(t)
        if reading is None:
            self._log("acquire", sensor.name, detail="no reading")
            return
        self._log("acquire", sensor.name)
        # Interpreted now, against the world as it is now; a lazy iterable is
        # drained here so that nothing it does leaks into the latency window.
        ops = list(sensor.interpret(reading, self.modeler.view.snapshot(), t))
        slot.busy_until_ns = self._now_ns + slot.latency_ns
        self._push(slot.busy_until_ns, _APPLY, slot.index, partial(self._apply, slot, ops))

    def _apply(self, slot: _SensorSlot, ops: list[Op]) -> None:
        version = self.modeler.apply(ops)
        slot.busy_until_ns = None
        self._log("apply", slot.sensor.name, version)

    def _step(self, slot: _EntitySlot) -> None:
        self._schedule_step(slot)
        slot.entity.step(self.now)
        self._log("step", slot.entity.name)
