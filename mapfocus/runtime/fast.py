"""The fast simulated runtime: :class:`~mapfocus.runtime.simulated.SimulatedRuntime`'s
events, in its order, at a fraction of its cost.

A team steps every robot's runtime at every physics step (20 Hz), and each
call runs a handful of events (a range scan and its apply, a radio read, a
focus pass, now and then a camera frame). With so little work per call, the
reference's per-event machinery is what costs: a ``_Due`` dataclass per
event whose ``__lt__`` runs in Python at every heap comparison, a
``functools.partial`` per event, a ``_Clock`` method call per schedule, a
``_log`` call per event even when nothing is recorded, and a new
:class:`~mapfocus.model.worldmodel.Snapshot` per acquisition.

:class:`FastRuntime` plays out the *same* schedule (see "Why it is exact"
below) with:

* heap entries that are plain tuples ``(time_ns, rank, index, slot)``:
  heapq compares them in C;
* one loop that dispatches on the rank, the clock arithmetic and the
  acquisition, apply and step code written inline (no per-event partial,
  no method call per schedule or log);
* a fast return when nothing is due before the end of the call;
* the snapshot handed to ``interpret`` reused while the world model's
  version has not changed since it was taken.

>>> from mapfocus.model.modeler import Upsert, WorldModeler
>>> from mapfocus.model.worldobject import WorldObject
>>> class Beacon:
...     def __init__(self, name, period, latency):
...         self.name, self.period, self.latency = name, period, latency
...     def read(self, t):
...         return t
...     def interpret(self, reading, world, t):
...         return [Upsert(WorldObject(self.name, "obstacle", timestamp=reading))]
>>> rt = FastRuntime(WorldModeler(), [Beacon("laser", 0.01, 0.001), Beacon("camera", 0.02, 0.025)])
>>> rt.run_for(0.03)
>>> print("\\n".join(str(e) for e in rt.trace))
0.000 acquire laser
0.000 acquire camera
0.001 apply   laser v1
0.010 acquire laser
0.011 apply   laser v2
0.020 acquire laser
0.020 drop    camera (busy until 0.025)
0.021 apply   laser v3
0.025 apply   camera v4

(the trace of the same example in :mod:`mapfocus.runtime.simulated`).

Why it is exact
    *Order.* The reference pops its heap by ``(time_ns, rank, index, seq)``.
    Among the entries pending at any moment, ``(time_ns, rank, index)`` is
    already unique: every sensor has exactly one pending acquisition (each
    acquisition pushes the next one), at most one pending apply (a busy
    sensor drops its acquisitions, so it pushes no second apply before its
    apply has run), and every entity one pending step; ranks and indices
    tell the kinds and the slots apart. So ``seq`` never decides, the tuple
    ``(time_ns, rank, index, slot)`` orders the entries exactly as the
    reference's keys do (and its ``slot`` is never compared), and heapq pops
    the same minimum at every step, including entries pushed while others of
    the same instant wait (an apply of latency 0 runs before the
    acquisitions still due at that instant, as in the reference).

    *Times.* Run ``k`` of a slot is due at ``anchor + k * period`` (integer
    ns), the clock reads the event's time while it runs, and ``t`` passed to
    ``read``, ``interpret`` and ``step`` is ``time_ns / 10**9``: the
    reference's arithmetic, expression for expression.

    *What each event does*, in the reference's order: an acquisition first
    schedules the next one, then drops (busy), or reads (a None reading
    ends it), takes the snapshot, drains ``interpret`` into a list, marks
    the sensor busy and schedules the apply; an apply writes the model and
    only then frees the sensor; a step schedules the next step, then steps.
    An exception raised by a sensor, an entity or the modeler leaves the
    queue, the clock and the busy marks as the reference leaves them.
    Methods are looked up on the instances at every call, as the reference
    does (a wrapper put on an instance, as ``mapfocus bench sim`` does, is
    seen).

    *The snapshot.* ``interpret`` gets a snapshot taken after ``read``, as
    in the reference. When the world model's version is the one of the
    snapshot this runtime took last, that snapshot is handed again. It
    shows the model as it is: the version grows with every write
    (:meth:`~mapfocus.model.worldmodel.VersionedStore._record`, in the same
    call as the write), so an unchanged version means the same objects in
    the same order; and what a snapshot holds is never written after it
    was taken (the writer copies first: copy-on-write), nor can a reader
    change it. Only the snapshot object's identity differs, and when a
    write next copies the model's dict. (The simulated runtimes are
    single-threaded: nothing writes the model between the version test
    and ``interpret``, nor during ``interpret`` but ``interpret`` itself,
    which a new version then shows at the next acquisition.)

``record=True`` keeps the same :class:`~mapfocus.runtime.simulated.Event`
trace as the reference (tested event for event in
``tests/test_fast_runtime.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from heapq import heappop, heappush

from mapfocus.model.modeler import Op, SensorProcessor, WorldModeler
from mapfocus.model.worldmodel import Snapshot
from mapfocus.runtime.base import PeriodicEntity, ScheduleError, _check_timing, _phase
from mapfocus.runtime.simulated import (
    _ACQUIRE,
    _APPLY,
    _NS_PER_S,
    _STEP,
    Event,
    _EventClock,
    _to_ns,
)

__all__ = ["FastRuntime"]


class _Slot:
    """A registered sensor or entity: its clock and, for a sensor, its busy state.

    Run ``runs`` is due at ``anchor_ns + runs * period_ns`` (the reference's
    ``_Clock``); ``ops`` holds the operations of the pending apply (at most
    one per sensor, see the module docstring).
    """

    __slots__ = ("anchor_ns", "busy_until_ns", "index", "latency_ns", "obj", "ops",
                 "period_ns", "runs")

    def __init__(self, obj: SensorProcessor | PeriodicEntity, index: int, anchor_ns: int,
                 period_ns: int, latency_ns: int) -> None:
        self.obj = obj
        self.index = index
        self.anchor_ns = anchor_ns
        self.period_ns = period_ns
        self.runs = 0
        self.latency_ns = latency_ns
        self.busy_until_ns: int | None = None
        self.ops: list[Op] = []


class FastRuntime(_EventClock):
    """:class:`~mapfocus.runtime.simulated.SimulatedRuntime`, faster: the same
    constructor, methods, events, order and trace (see the module docstring
    for what it does differently and why it is exact).

    Events due at the same instant run applies first, then acquisitions,
    then entity steps; within each class, in registration order. Exceptions
    raised by sensors or entities propagate out of :meth:`run_until`.
    (``modeler`` and ``record`` are read once per :meth:`run_until`, not
    at every event: set them between calls.)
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
        self._queue: list[tuple[int, int, int, _Slot]] = []
        self._sensors: list[_Slot] = []
        self._entities: list[_Slot] = []
        # The snapshot last handed to interpret (reused while its version is current).
        self._snapshot: Snapshot | None = None
        for sensor in sensors:
            self.add_sensor(sensor)
        for entity in entities:
            self.add_entity(entity)

    def add_sensor(self, sensor: SensorProcessor) -> None:
        """Register ``sensor``; its first acquisition is at ``now + phase``.

        ``period``, ``latency`` and ``phase`` are read once, here.
        """
        _check_timing(sensor.name, sensor.period, latency=sensor.latency, phase=_phase(sensor))
        slot = self._slot(sensor, len(self._sensors), _to_ns(sensor.latency))
        self._sensors.append(slot)
        self._schedule(slot, _ACQUIRE)

    def add_entity(self, entity: PeriodicEntity) -> None:
        """Register ``entity``; its first step is at ``now + phase``."""
        _check_timing(entity.name, entity.period, phase=_phase(entity))
        slot = self._slot(entity, len(self._entities), 0)
        self._entities.append(slot)
        self._schedule(slot, _STEP)

    # -- scheduling -------------------------------------------------------
    def _slot(self, obj: SensorProcessor | PeriodicEntity, index: int,
              latency_ns: int) -> _Slot:
        period_ns = _to_ns(obj.period)
        if period_ns < 1:
            raise ScheduleError(f"'{obj.name}': period {obj.period!r} s rounds to 0 ns")
        return _Slot(obj, index, self._now_ns + _to_ns(_phase(obj)), period_ns, latency_ns)

    def _schedule(self, slot: _Slot, rank: int) -> None:
        due = slot.anchor_ns + slot.runs * slot.period_ns
        slot.runs += 1
        heappush(self._queue, (due, rank, slot.index, slot))

    def _run_to(self, end_ns: int) -> None:
        if end_ns < self._now_ns:
            raise ScheduleError(
                f"cannot run back in time, to {end_ns / _NS_PER_S} s from {self.now} s")
        queue = self._queue
        if not queue or queue[0][0] >= end_ns:  # nothing due: the usual call, made cheap
            self._now_ns = end_ns
            return
        record, trace = self.record, self.trace
        modeler = self.modeler
        while queue and queue[0][0] < end_ns:
            now_ns, rank, _, slot = heappop(queue)
            self._now_ns = now_ns
            t = now_ns / _NS_PER_S
            if rank == _ACQUIRE:
                # The sensor's clock ticks whatever this acquisition turns out to be.
                runs = slot.runs
                slot.runs = runs + 1
                heappush(queue, (slot.anchor_ns + runs * slot.period_ns, _ACQUIRE, slot.index,
                                 slot))
                sensor: SensorProcessor = slot.obj  # type: ignore[assignment]
                busy = slot.busy_until_ns
                if busy is not None:
                    if record:
                        trace.append(Event(t, "drop", sensor.name, None,
                                           f"busy until {busy / _NS_PER_S:.3f}"))
                    continue
                reading = sensor.read(t)
                if reading is None:
                    if record:
                        trace.append(Event(t, "acquire", sensor.name, None,
                                           "no reading"))
                    continue
                if record:
                    trace.append(Event(t, "acquire", sensor.name))
                view = modeler.view
                snap = self._snapshot
                if snap is None or snap.version != view.version:
                    snap = self._snapshot = view.snapshot()
                # Drained now, so that nothing a lazy iterable does leaks into
                # the latency window (as in the reference).
                slot.ops = list(sensor.interpret(reading, snap, t))
                busy = slot.busy_until_ns = self._now_ns + slot.latency_ns
                heappush(queue, (busy, _APPLY, slot.index, slot))
            elif rank == _APPLY:
                ops, slot.ops = slot.ops, []
                version = modeler.apply(ops)
                slot.busy_until_ns = None
                if record:
                    trace.append(Event(t, "apply", slot.obj.name, version))
            else:
                runs = slot.runs
                slot.runs = runs + 1
                heappush(queue, (slot.anchor_ns + runs * slot.period_ns, _STEP, slot.index, slot))
                entity: PeriodicEntity = slot.obj  # type: ignore[assignment]
                entity.step(t)
                if record:
                    trace.append(Event(t, "step", entity.name))
        self._now_ns = end_ns
