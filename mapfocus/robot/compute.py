"""One processor per robot: the bounded computation its mind shares.

With a compute ``rate`` (units per simulated second, a scenario's
``compute:`` section) every robot has one :class:`Processor`, shared by
its Map Focuser, its World Modeler's message handling, its behaviour tree
and its Selector. The work each does is tallied by kind
(:class:`~mapfocus.lang.compute.Work`) and priced by the declared costs
(:class:`~mapfocus.lang.compute.ComputeCosts`):

* **background work** -- Focuser passes (:class:`MeteredFocuser`: the
  world model's size at each pass, focus on; nothing with focus off, where
  IsLocal is always true and no metric is evaluated), messages taken in
  (:class:`MeteredSensor`), the tree's conditions, selections and games --
  is done when it happens (the focused map and the ticks are never late) and
  *paid* from the processor's capacity at the next control step: of the
  capacity ``rate x (t - t_prev)`` since the previous step, the background
  work charged since then (and any debt left from earlier steps) is taken
  first; what it cannot pay is carried as a debt to later steps;
* **the decision in the making** gets its share of the capacity, and is
  committed once it has received its own work (``Decision.tally()``
  priced); the next decision starts at once. How the capacity is split
  when the two together want more than there is, is the declared
  ``schedule`` (:data:`~mapfocus.lang.compute.SCHEDULES`):

  - ``shared`` (the default): the background and the deliberation are two
    threads of equal priority, as an operating system runs them: each gets
    at least half of the capacity, and what one does not need the other
    gets. A decision is then at most twice as slow as on an idle processor,
    never starved; what the background cannot be given is carried as a
    debt (its lateness is not simulated: the focused map stays current);
  - ``priority``: the background is paid first, the debt included, and the
    decision gets what is left -- a robot whose background work outgrows
    its processor never decides again.

  With no background work either way is the Selector-only model
  (``done = t + work / rate``).

The reactive path (range scanners, obstacle avoidance, physics) is never
counted and never delayed. Everything here is a function of simulated time
and of counts taken from the meaning of the work, so the fast and the
reference engines give the same times.

>>> from mapfocus.lang.compute import ComputeCosts, Work
>>> p = Processor(rate=2.0, costs=ComputeCosts(), meter=Work(), schedule="priority")
>>> p.advance(0.0)                 # the first step: no capacity yet
>>> p.start(0.0, Work(conditions=3))  # 3 units: done at 1.5 s without load
1.5
>>> p.meter.focus_objects += 1     # 1 unit of background work by 0.5 s
>>> p.advance(0.5); p.done         # it is paid first: the decision waits 0.5 s more
2.0
>>> p.meter.messages += 4          # 4 units more by 1.0 s: 1 paid now, 3 owed
>>> p.advance(1.0); p.done, p.debt
(2.5, 3.0)

Shared, the same load: each half of the 1 unit of each half second goes to
either thread while both want it, so the decision is done at 2.0 s:

>>> p = Processor(rate=2.0, costs=ComputeCosts(), meter=Work())
>>> p.advance(0.0); p.start(0.0, Work(conditions=3))
1.5
>>> p.meter.focus_objects += 1; p.advance(0.5); p.done, p.debt
(1.75, 0.5)
>>> p.meter.messages += 4; p.advance(1.0); p.done, p.debt
(2.0, 4.0)
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from mapfocus.lang.compute import ComputeCosts, Work
from mapfocus.model.modeler import SensorProcessor
from mapfocus.model.worldmodel import Snapshot, WorldModelView
from mapfocus.runtime import PeriodicEntity

__all__ = ["DONE_TOLERANCE", "MeteredFocuser", "MeteredSensor", "Processor", "metered_sensors"]

#: A decision is done when its time is at most this much after now (s): the
#: tolerance of float sums of step lengths.
DONE_TOLERANCE = 1e-9


@dataclass
class Processor:
    """A robot's processor: its ``rate``, the ``costs`` of each kind of work,
    the ``meter`` its background work is tallied in (None: no background work
    is counted), the debt of background work not yet paid, and the decision
    in the making (see the module)."""

    rate: float
    costs: ComputeCosts
    meter: Work | None = None
    #: How the capacity is split under overload (see the module).
    schedule: str = "shared"
    #: Background units charged but not yet paid.
    debt: float = 0.0
    #: When the decision in the making is done if no more background work
    #: comes, and when it started (None: none); the units it still needs.
    done: float | None = None
    started: float = 0.0
    remaining: float = 0.0
    #: The work of the decisions started (tallied by kind), and the latency of
    #: those committed.
    decisions: Work = field(default_factory=Work)
    latencies: list[float] = field(default_factory=list)
    _t: float | None = None
    _seen: Work = field(default_factory=Work)

    def advance(self, t: float) -> None:
        """Pay, from the capacity since the last call, the background work
        charged since then and the debt; the rest goes to the decision in the
        making (whose done time moves by what the background took)."""
        if self.meter is not None:
            now = self.meter.copy()
            self.debt += self.costs.price(now.minus(self._seen))
            self._seen = now
        if self._t is not None and t > self._t:
            capacity = self.rate * (t - self._t)
            wanted = self.remaining if self.done is not None else 0.0
            if self.schedule == "priority":
                to_background = min(self.debt, capacity)
            else:  # shared: at least half each while both want it
                to_background = min(self.debt, max(capacity / 2, capacity - wanted))
            self.debt -= to_background
            if self.done is not None:
                self.remaining -= min(wanted, capacity - to_background)
                self.done = t + self.remaining / self.rate
        self._t = t

    def ready(self, t: float) -> bool:
        """Whether the decision in the making is done by ``t``."""
        return self.done is not None and self.done <= t + DONE_TOLERANCE

    def start(self, t: float, work: Work) -> float:
        """Start a decision of ``work`` at ``t``; the time it is done if no
        background work comes."""
        self.decisions.add(work)
        self.remaining = self.costs.price(work)
        self.started, self.done = t, t + self.remaining / self.rate
        return self.done

    def commit(self, t: float) -> None:
        """The decision in the making is committed at ``t``."""
        self.latencies.append(t - self.started)
        self.done, self.remaining = None, 0.0

    def total(self) -> Work:
        """All the work counted: the decisions' and the background's."""
        out = self.decisions.copy()
        if self.meter is not None:
            out.add(self.meter)
        return out


class MeteredSensor:
    """A sensor whose readings are messages the World Modeler takes in: each
    message of each reading charges one ``message`` to ``meter``; otherwise
    ``inner`` itself (its name, period, latency, phase, readings and
    operations)."""

    def __init__(self, inner: SensorProcessor, meter: Work) -> None:
        self.inner, self.meter = inner, meter
        self.name, self.period, self.latency = inner.name, inner.period, inner.latency
        phase = getattr(inner, "phase", None)
        if phase is not None:
            self.phase = phase

    def read(self, t: float) -> Any:
        return self.inner.read(t)

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Any]:
        self.meter.messages += len(reading)
        return self.inner.interpret(reading, world, t)


def metered_sensors(sensors: Iterable[SensorProcessor], meter: Work) -> list[SensorProcessor]:
    """``sensors`` with the radio receiver (the sensor named ``radio``) metered."""
    return [MeteredSensor(s, meter) if s.name == "radio" else s for s in sensors]


class MeteredFocuser:
    """A Map Focuser as the runtime's periodic entity, charging ``meter`` one
    ``focus_object`` per world-model object at every pass (the size of the
    model the pass reads, by the focuser's period: what the reference
    evaluates, whatever a faster focuser skips), nothing when ``focus_on`` is
    false (IsLocal always true: no metric is evaluated)."""

    def __init__(self, inner: PeriodicEntity, world: WorldModelView, meter: Work,
                 *, focus_on: bool) -> None:
        self.inner, self.world, self.meter, self.focus_on = inner, world, meter, focus_on
        self.name, self.period = inner.name, inner.period
        phase = getattr(inner, "phase", None)
        if phase is not None:
            self.phase = phase

    def step(self, t: float) -> None:
        if self.focus_on:
            self.meter.focus_objects += len(self.world)
        self.inner.step(t)
