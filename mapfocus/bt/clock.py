"""The robot's clock inside behaviour trees: timeouts that never read the wall.

py_trees' :class:`~py_trees.decorators.Timeout` reads :func:`time.monotonic`,
so a simulation that ticks faster or slower than real time, or is replayed,
would time out at different ticks. :class:`ClockTimeout` is the same
decorator reading a clock it is given (the robot's, or a simulation's), and
:class:`SimClock` is the simplest such clock: time moves only when told.

>>> import py_trees
>>> clock = SimClock()
>>> slow = py_trees.behaviours.Running("slow")
>>> timeout = ClockTimeout("1s", slow, duration=1.0, clock=clock)
>>> timeout.tick_once(); timeout.status
<Status.RUNNING: 'RUNNING'>
>>> clock.advance(1.5); timeout.tick_once(); timeout.status, slow.status
(<Status.FAILURE: 'FAILURE'>, <Status.INVALID: 'INVALID'>)
>>> timeout.feedback_message
'timed out'

This is the *stock-behaviour* variant: its tick, stop and feedback messages
are py_trees' own, line for line, with ``time.monotonic()`` replaced by
``clock()``. :class:`mapfocus.bt.lean.ClockTimeout` is its lean subclass.
"""

from __future__ import annotations

from collections.abc import Callable

from py_trees import behaviour, common, decorators

__all__ = ["Clock", "ClockTimeout", "SimClock"]

Clock = Callable[[], float]


class SimClock:
    """A manual clock for simulations and tests: ``clock()`` is the time,
    :meth:`advance` moves it.

    >>> c = SimClock(10.0)
    >>> c.advance(0.25); c()
    10.25
    """

    def __init__(self, start: float = 0.0) -> None:
        self.now = start

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        """Move the time forward (or back, for tests that need it)."""
        self.now += seconds


class ClockTimeout(decorators.Timeout):
    """py_trees' Timeout, reading ``clock()`` instead of the monotonic clock.

    Fails (and stops its RUNNING child with INVALID) on the first tick at
    which the child is still RUNNING and ``clock() > start + duration``,
    where ``start`` is the clock when the decorator was (re)initialised.
    """

    def __init__(self, name: str, child: behaviour.Behaviour, duration: float,
                 clock: Clock) -> None:
        super().__init__(name=name, child=child, duration=duration)
        self.clock = clock

    def initialise(self) -> None:
        """Start the countdown (py_trees' code, on the robot's clock)."""
        self.finish_time = self.clock() + self.duration
        self.feedback_message = ""

    def update(self) -> common.Status:
        """py_trees' Timeout.update with ``time.monotonic()`` -> ``clock()``."""
        current_time = self.clock()
        if self.decorated.status == common.Status.RUNNING and current_time > self.finish_time:
            self.feedback_message = "timed out"
            self.logger.debug(f"{self.__class__.__name__}.update() {self.feedback_message}")
            self.decorated.stop(common.Status.INVALID)
            return common.Status.FAILURE
        if self.decorated.status == common.Status.RUNNING:
            self.feedback_message = (
                f"time still ticking ... [remaining: {self.finish_time - current_time}s]")
        else:
            self.feedback_message = "child finished before timeout triggered"
        return self.decorated.status
