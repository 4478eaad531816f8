"""A real-time runtime: one thread per sensor and per periodic entity.

This is how a robot runs the World Modeler (section 3.1): every sensor reads
and interprets in its own thread, so a camera spending 200 ms on a frame
never delays the laser that warns of a collision. The World Modeler
serialises the writes; the periodic entities (Map Focuser, Selector) only
read, so they need no lock of their own.

A sensor thread repeats, on its period's boundaries::

    t = runtime.now
    reading = sensor.read(t)
    if reading is not None:
        modeler.process(sensor, reading, t)   # interpret against a snapshot, apply

and an entity thread calls ``entity.step(runtime.now)``. Work that overruns
its period skips the boundaries it missed instead of catching up in a burst.
Sensors that compute from what the model held use
:class:`~mapfocus.model.modeler.CompareAndSet`, and ``process`` interprets
their reading again when another sensor overtook them (see
:mod:`mapfocus.model.modeler` for which operation to use when).

When a thread raises
--------------------
What happens is declared, for the whole runtime (``on_error=``) or per
sensor or entity (an optional ``on_error`` attribute, as ``phase``):

* ``"restart"`` (the default): the thread waits, then carries on with its
  schedule. The wait is the :class:`Backoff`'s: ``initial`` s after a
  failure, ``factor`` times longer after each further failure in a row, at
  most ``cap`` s; a cycle that succeeds starts it again from ``initial``. A
  camera whose driver throws once loses one frame, not the camera; one that
  throws at every frame is retried every ``cap`` s, not in a busy loop.
* ``"stop"``: the runtime stops -- every thread ends, so the robot neither
  senses nor acts -- for a sensor the robot must not run without.
  :attr:`ThreadedRuntime.stopped_by` says which failure, and
  :meth:`ThreadedRuntime.wait` returns.

Either way each failure is reported: logged on the ``mapfocus.runtime.threaded``
logger (with its traceback) and kept in :attr:`ThreadedRuntime.errors` (the
first 1000; :attr:`~ThreadedRuntime.failure_count` counts them all), and
:meth:`ThreadedRuntime.stop` re-raises the first one as a
:class:`~mapfocus.runtime.RuntimeFaultError`.

>>> from mapfocus.model.modeler import WorldModeler
>>> class Flaky:
...     name, period, latency, reads = "camera", 0.001, 0.0, 0
...     def read(self, t):
...         self.reads += 1
...         if self.reads == 1:
...             raise OSError("grabber timed out")
...         return None                           # nothing seen this time
>>> camera = Flaky()
>>> rt = ThreadedRuntime(WorldModeler(), [camera], backoff=Backoff(initial=0.001))
>>> rt.start()
>>> while camera.reads < 3:                       # it failed once and carried on
...     time.sleep(0.001)
>>> rt.failure_count
1
>>> rt.stop()
Traceback (most recent call last):
...
mapfocus.runtime.base.RuntimeFaultError: mapfocus-sensor-camera raised OSError: grabber timed out
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Literal, get_args

from mapfocus.model.modeler import DEFAULT_RETRIES, SensorProcessor, WorldModeler
from mapfocus.runtime.base import (
    PeriodicEntity,
    RuntimeFaultError,
    ScheduleError,
    _check_timing,
    _phase,
)

__all__ = ["ERROR_POLICIES", "Backoff", "ErrorPolicy", "ThreadedRuntime"]

#: What a thread does when its work raises (see the module docstring).
ErrorPolicy = Literal["restart", "stop"]
ERROR_POLICIES: tuple[str, ...] = get_args(ErrorPolicy)

#: How many faults :attr:`ThreadedRuntime.errors` keeps (all are logged and counted).
_KEPT_ERRORS = 1000

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Backoff:
    """How long a thread waits after a failure before it runs again (s).

    ``initial`` after the first failure, ``factor`` times longer after each
    further one in a row, never more than ``cap``.

    >>> b = Backoff(initial=0.1, factor=2.0, cap=0.5)
    >>> [b.after(n) for n in range(1, 6)]
    [0.1, 0.2, 0.4, 0.5, 0.5]
    >>> Backoff(initial=0)
    Traceback (most recent call last):
    ...
    mapfocus.runtime.base.ScheduleError: backoff: initial must be a positive number of s, not 0
    """

    initial: float = 0.05
    factor: float = 2.0
    cap: float = 5.0

    def __post_init__(self) -> None:
        for label, value in (("initial", self.initial), ("cap", self.cap)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ScheduleError(f"backoff: {label} must be a positive number of s, "
                                    f"not {value!r}")
        if not (isinstance(self.factor, int | float) and math.isfinite(self.factor)
                and self.factor >= 1):
            raise ScheduleError(f"backoff: factor must be a number >= 1, not {self.factor!r}")
        if self.cap < self.initial:
            raise ScheduleError(f"backoff: cap ({self.cap!r} s) is below initial "
                                f"({self.initial!r} s)")

    def after(self, failures: int) -> float:
        """The wait after ``failures`` failures in a row (``failures >= 1``)."""
        delay = self.initial
        for _ in range(failures - 1):
            if delay >= self.cap:
                break
            delay *= self.factor
        return min(delay, self.cap)


def _policy(obj: object, default: str) -> str:
    """The ``on_error`` ``obj`` declares, else ``default``; refused unless known."""
    policy = getattr(obj, "on_error", None)
    policy = default if policy is None else policy
    if policy not in ERROR_POLICIES:
        name = getattr(obj, "name", "runtime")
        raise ScheduleError(f"'{name}': on_error must be one of "
                            f"{', '.join(map(repr, ERROR_POLICIES))}, not {policy!r}")
    return str(policy)


def _next_run(run: int, elapsed: float, period: float) -> int:
    """Index of the next run after ``run``, skipping boundaries already past."""
    return max(run + 1, math.floor(elapsed / period) + 1)


class ThreadedRuntime:
    """Runs sensors and periodic entities in daemon threads on the wall clock.

    :attr:`now` is seconds since :meth:`start` (monotonic clock). Threads are
    named ``mapfocus-sensor-<name>`` and ``mapfocus-entity-<name>``. Use it as
    a context manager, or call :meth:`start` and :meth:`stop`; a runtime runs
    once. ``on_error`` and ``backoff`` say what a thread that raises does
    (see the module docstring); ``retries`` bounds how many times a sensor's
    reading is interpreted again after a compare-and-set conflict.
    """

    def __init__(
        self,
        modeler: WorldModeler,
        sensors: Sequence[SensorProcessor],
        entities: Sequence[PeriodicEntity] = (),
        *,
        on_error: ErrorPolicy = "restart",
        backoff: Backoff | None = None,
        retries: int = DEFAULT_RETRIES,
    ) -> None:
        self.modeler = modeler
        self.on_error = _policy(None, on_error)
        self.backoff = Backoff() if backoff is None else backoff
        if not (isinstance(retries, int) and retries >= 0):
            raise ScheduleError(f"retries must be a whole number >= 0, not {retries!r}")
        self.retries = retries
        self._stopping = threading.Event()
        self._lock = threading.Lock()  # guards what follows across threads
        self._threads: list[threading.Thread] = []
        self._errors: list[RuntimeFaultError] = []
        self._failures = 0
        self._stopped_by: RuntimeFaultError | None = None
        self._reported = False
        self._t0: float | None = None
        for sensor in sensors:
            self.add_sensor(sensor)
        for entity in entities:
            self.add_entity(entity)

    @property
    def now(self) -> float:
        """Seconds since :meth:`start` (0.0 before it)."""
        return 0.0 if self._t0 is None else time.monotonic() - self._t0

    @property
    def running(self) -> bool:
        """True between :meth:`start` and :meth:`stop`."""
        return self._t0 is not None and not self._stopping.is_set()

    @property
    def errors(self) -> tuple[RuntimeFaultError, ...]:
        """Faults so far, oldest first (the first 1000): every exception raised
        in a thread, and the threads that would not stop."""
        with self._lock:
            return tuple(self._errors)

    @property
    def failure_count(self) -> int:
        """How many times a thread's work raised (restarts included)."""
        with self._lock:
            return self._failures

    @property
    def stopped_by(self) -> RuntimeFaultError | None:
        """The failure that stopped the runtime under the ``"stop"`` policy, if any."""
        with self._lock:
            return self._stopped_by

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the runtime is stopping (:meth:`stop`, or a failure under
        the ``"stop"`` policy) or ``timeout`` s passed; True if it is stopping."""
        return self._stopping.wait(timeout)

    def add_sensor(self, sensor: SensorProcessor) -> None:
        """Register ``sensor``; while running, its thread starts at once."""
        _check_timing(sensor.name, sensor.period, latency=sensor.latency, phase=_phase(sensor))
        policy = _policy(sensor, self.on_error)
        work = _sense_cycle(self.modeler, sensor, self.retries)
        self._add(f"mapfocus-sensor-{sensor.name}", sensor.period, _phase(sensor), work, policy)

    def add_entity(self, entity: PeriodicEntity) -> None:
        """Register ``entity``; while running, its thread starts at once."""
        _check_timing(entity.name, entity.period, phase=_phase(entity))
        policy = _policy(entity, self.on_error)
        self._add(f"mapfocus-entity-{entity.name}", entity.period, _phase(entity), entity.step,
                  policy)

    def start(self) -> None:
        """Start the clock and every thread."""
        with self._lock:
            if self._t0 is not None or self._stopping.is_set():
                raise RuntimeFaultError("this runtime was already started or stopped; it runs once")
            self._t0 = time.monotonic()
            for thread in self._threads:
                thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        """Ask every thread to stop, join them, and raise the first fault if any.

        ``timeout`` bounds the whole join; a thread still busy after it (an
        ``interpret`` that never returns) is reported as a fault. A fault is
        raised once, by the first ``stop`` that finds it.
        """
        self._stopping.set()
        deadline = time.monotonic() + timeout
        with self._lock:
            threads = [t for t in self._threads if t.ident is not None]  # the started ones
        for thread in threads:
            thread.join(max(0.0, deadline - time.monotonic()))
        self._report_stuck(threads, timeout)
        self._raise_first_fault()

    def __enter__(self) -> ThreadedRuntime:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()

    # -- threads ----------------------------------------------------------
    def _add(self, name: str, period: float, phase: float, work: Callable[[float], None],
             policy: str) -> None:
        with self._lock:
            if self._stopping.is_set():
                raise RuntimeFaultError(f"cannot add '{name}': the runtime was stopped")
            # A late-comer's schedule starts when it is added, as in SimulatedRuntime.
            anchor = 0.0 if self._t0 is None else self.now
            thread = threading.Thread(target=self._loop, name=name, daemon=True,
                                      args=(anchor + phase, period, work, policy))
            self._threads.append(thread)
            if self._t0 is not None:
                thread.start()

    def _loop(self, origin: float, period: float, work: Callable[[float], None],
              policy: str) -> None:
        run = 0
        failures = 0  # in a row
        while self._sleep_until(origin + run * period):
            try:
                work(self.now)
            except Exception as exc:
                failures += 1
                if not self._fail(exc, policy, failures):
                    return
                if self._stopping.wait(self.backoff.after(failures)):
                    return
            else:
                failures = 0
            run = _next_run(run, self.now - origin, period)

    def _sleep_until(self, due: float) -> bool:
        """Wait for ``due``; False when the runtime is stopping instead."""
        # Looping guards against a wait that wakes a hair early.
        while (delay := due - self.now) > 0:
            if self._stopping.wait(delay):
                return False
        return not self._stopping.is_set()

    # -- faults -----------------------------------------------------------
    def _fail(self, exc: Exception, policy: str, failures: int) -> bool:
        """Report a failure of this thread's work; True if the thread carries on."""
        where = threading.current_thread().name
        fault = RuntimeFaultError(
            f"{where} raised {type(exc).__name__}: {exc}", where=where, original=exc
        )
        with self._lock:
            self._failures += 1
            if len(self._errors) < _KEPT_ERRORS:
                self._errors.append(fault)
            if policy == "stop" and self._stopped_by is None:
                self._stopped_by = fault
        if policy == "stop":
            _log.error("%s; stopping the runtime (on_error='stop')", fault, exc_info=exc)
            self._stopping.set()  # every thread ends: the robot stops
            return False
        _log.warning("%s; restarting in %.3g s (failure %d in a row)", fault,
                     self.backoff.after(failures), failures, exc_info=exc)
        return True

    def _report_stuck(self, threads: Sequence[threading.Thread], timeout: float) -> None:
        stuck = [t.name for t in threads if t.is_alive()]
        if stuck:
            fault = RuntimeFaultError(f"still running {timeout} s after stop(): {', '.join(stuck)}")
            with self._lock:
                self._errors.append(fault)

    def _raise_first_fault(self) -> None:
        with self._lock:
            if self._reported or not self._errors:
                return
            self._reported = True
            first = self._errors[0]
        raise first


def _sense_cycle(modeler: WorldModeler, sensor: SensorProcessor,
                 retries: int) -> Callable[[float], None]:
    """One sensor cycle at time ``t``: read, interpret against a snapshot, apply
    (interpreting again after a compare-and-set conflict, up to ``retries`` times)."""

    def sense(t: float) -> None:
        reading = sensor.read(t)
        if reading is not None:
            modeler.process(sensor, reading, t, retries=retries)

    return sense
