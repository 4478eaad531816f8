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
        modeler.apply(sensor.interpret(reading, modeler.view.snapshot(), t))

and an entity thread calls ``entity.step(runtime.now)``. Work that overruns
its period skips the boundaries it missed instead of catching up in a burst.
An exception ends only the thread that raised it; :meth:`ThreadedRuntime.stop`
re-raises the first one as a :class:`~mapfocus.runtime.RuntimeFaultError`.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from types import TracebackType

from mapfocus.model.modeler import SensorProcessor, WorldModeler
from mapfocus.runtime.base import PeriodicEntity, RuntimeFaultError, _check_timing, _phase

__all__ = ["ThreadedRuntime"]


def _next_run(run: int, elapsed: float, period: float) -> int:
    """Index of the next run after ``run``, skipping boundaries already past."""
    return max(run + 1, math.floor(elapsed / period) + 1)


class ThreadedRuntime:
    """Runs sensors and periodic entities in daemon threads on the wall clock.

    :attr:`now` is seconds since :meth:`start` (monotonic clock). Threads are
    named ``mapfocus-sensor-<name>`` and ``mapfocus-entity-<name>``. Use it as
    a context manager, or call :meth:`start` and :meth:`stop`; a runtime runs
    once.
    """

    def __init__(
        self,
        modeler: WorldModeler,
        sensors: Sequence[SensorProcessor],
        entities: Sequence[PeriodicEntity] = (),
    ) -> None:
        self.modeler = modeler
        self._stopping = threading.Event()
        self._lock = threading.Lock()  # guards what follows across threads
        self._threads: list[threading.Thread] = []
        self._errors: list[RuntimeFaultError] = []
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
        """Faults so far: exceptions raised in threads, threads that would not stop."""
        with self._lock:
            return tuple(self._errors)

    def add_sensor(self, sensor: SensorProcessor) -> None:
        """Register ``sensor``; while running, its thread starts at once."""
        _check_timing(sensor.name, sensor.period, latency=sensor.latency, phase=_phase(sensor))
        work = _sense_cycle(self.modeler, sensor)
        self._add(f"mapfocus-sensor-{sensor.name}", sensor.period, _phase(sensor), work)

    def add_entity(self, entity: PeriodicEntity) -> None:
        """Register ``entity``; while running, its thread starts at once."""
        _check_timing(entity.name, entity.period, phase=_phase(entity))
        self._add(f"mapfocus-entity-{entity.name}", entity.period, _phase(entity), entity.step)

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
    def _add(self, name: str, period: float, phase: float, work: Callable[[float], None]) -> None:
        with self._lock:
            if self._stopping.is_set():
                raise RuntimeFaultError(f"cannot add '{name}': the runtime was stopped")
            # A late-comer's schedule starts when it is added, as in SimulatedRuntime.
            anchor = 0.0 if self._t0 is None else self.now
            thread = threading.Thread(
                target=self._loop, args=(anchor + phase, period, work), name=name, daemon=True
            )
            self._threads.append(thread)
            if self._t0 is not None:
                thread.start()

    def _loop(self, origin: float, period: float, work: Callable[[float], None]) -> None:
        run = 0
        while self._sleep_until(origin + run * period):
            try:
                work(self.now)
            except Exception as exc:
                self._fail(exc)
                return
            run = _next_run(run, self.now - origin, period)

    def _sleep_until(self, due: float) -> bool:
        """Wait for ``due``; False when the runtime is stopping instead."""
        # Looping guards against a wait that wakes a hair early.
        while (delay := due - self.now) > 0:
            if self._stopping.wait(delay):
                return False
        return not self._stopping.is_set()

    # -- faults -----------------------------------------------------------
    def _fail(self, exc: Exception) -> None:
        where = threading.current_thread().name
        fault = RuntimeFaultError(
            f"{where} raised {type(exc).__name__}: {exc}", where=where, original=exc
        )
        with self._lock:
            self._errors.append(fault)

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


def _sense_cycle(modeler: WorldModeler, sensor: SensorProcessor) -> Callable[[float], None]:
    """One sensor cycle at time ``t``: read, interpret against a snapshot, apply."""

    def sense(t: float) -> None:
        reading = sensor.read(t)
        if reading is not None:
            modeler.apply(sensor.interpret(reading, modeler.view.snapshot(), t))

    return sense
