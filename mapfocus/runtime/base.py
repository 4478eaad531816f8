"""What every runtime shares: the periodic-entity protocol, timing checks, faults.

See :mod:`mapfocus.runtime` for the two runtimes built on it.
"""


from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

from mapfocus.errors import MapFocusError


@runtime_checkable
class PeriodicEntity(Protocol):
    """An active entity that a runtime steps every ``period`` seconds.

    ``step(t)`` does one cycle of work at time ``t`` (seconds since the
    runtime's start), e.g. the Map Focuser refreshing the focused map.
    """

    name: str
    period: float

    def step(self, t: float) -> None:
        """Do one cycle of work at time ``t``."""
        ...


class RuntimeFaultError(MapFocusError, RuntimeError):
    """A runtime could not do its job: a thread raised, hung, or was misused.

    ``where`` names the thread (``mapfocus-sensor-<name>``, ...) and
    ``original`` is the exception it raised, also kept as ``__cause__`` so the
    traceback shows where it came from.
    """

    def __init__(
        self, message: str, *, where: str = "", original: BaseException | None = None
    ) -> None:
        super().__init__(message)
        self.where = where
        self.original = original
        self.__cause__ = original


class ScheduleError(MapFocusError, ValueError):
    """A period, latency, phase or time that cannot be scheduled."""


def _phase(obj: object) -> float:
    """The optional ``phase`` of a sensor or entity (0 when it has none)."""
    return float(getattr(obj, "phase", 0.0))


def _check_timing(name: str, period: float, *, latency: float = 0.0, phase: float = 0.0) -> None:
    """Refuse timings no schedule can honour, before anything runs."""
    if not (math.isfinite(period) and period > 0):
        raise ScheduleError(f"'{name}': period must be a positive number of s, not {period!r}")
    for label, value in (("latency", latency), ("phase", phase)):
        if not (math.isfinite(value) and value >= 0):
            raise ScheduleError(f"'{name}': {label} must be >= 0 s, not {value!r}")


__all__ = ["PeriodicEntity", "RuntimeFaultError", "ScheduleError"]
