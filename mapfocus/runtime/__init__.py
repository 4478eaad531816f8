"""Runtimes: what makes the sensors and the periodic entities run, and when.

Section 3.1 of the paper asks that "sensor inputs have to be read and
processed in parallel", so that a laser beam warning of a collision is not
postponed until a time-consuming image interpretation is done. Two runtimes
give that parallelism to the *same* objects:

* :class:`~mapfocus.runtime.simulated.SimulatedRuntime` runs them on simulated
  time, as a deterministic discrete-event scheduler: for experiments and tests,
  where the same inputs must give the same trace;
* :class:`~mapfocus.runtime.threaded.ThreadedRuntime` runs them on the wall
  clock, one thread each: for real robots.

:class:`~mapfocus.runtime.fast.FastRuntime` is the simulated runtime's fast
twin (the fast engine's): the same events in the same order, the same trace,
for a fraction of the scheduling cost; ``SimulatedRuntime`` stays the
reference it is tested against.

Both drive :class:`~mapfocus.model.modeler.SensorProcessor` s, which write the
world model through the :class:`~mapfocus.model.modeler.WorldModeler`, and
:class:`PeriodicEntity` s (the Map Focuser, the Selector), which only read it.
Either kind may carry an optional ``phase`` attribute (s, default 0): the
offset of its first run, to stagger entities that share a period.

What it may import
    :mod:`mapfocus.errors`, :mod:`mapfocus.diagnostics`, ``model`` and
    ``focus``; the standard library (threading, heapq).

What it must never import
    ``lang`` and every layer above it: a runtime runs whatever entities it is
    given, built from YAML or not.
"""

from __future__ import annotations

from mapfocus.runtime.base import PeriodicEntity, RuntimeFaultError, ScheduleError
from mapfocus.runtime.fast import FastRuntime
from mapfocus.runtime.simulated import Event, EventKind, SimulatedRuntime
from mapfocus.runtime.threaded import Backoff, ThreadedRuntime

__all__ = [
    "Backoff",
    "Event",
    "EventKind",
    "FastRuntime",
    "PeriodicEntity",
    "RuntimeFaultError",
    "ScheduleError",
    "SimulatedRuntime",
    "ThreadedRuntime",
]
