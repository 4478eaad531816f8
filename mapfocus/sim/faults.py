"""The scenario's ``faults:`` as the simulator plays them: who is struck, and when.

A :class:`FaultSchedule` is made by :class:`~mapfocus.sim.world.SimWorld`
when the scenario declares faults (:mod:`mapfocus.lang.faultspec` says what
each kind means). After every step the world asks it to :meth:`~FaultSchedule.update`:
faults whose time has come start, those whose time is up end, triggers
watch the grips, deliveries and what each robot runs (the team reports
its robots' decisions through :meth:`~FaultSchedule.observe`). Each start
and end is a trace event, ``fault start NAME KIND ROBOTS`` and ``fault end
NAME``. What is in force is kept as plain sets the world, the radio and the
team read every step: :attr:`~FaultSchedule.halted` (stopped robots),
:attr:`~FaultSchedule.mute` / :attr:`~FaultSchedule.deaf` (radios that do
not send / receive, with the reason the trace gives), the sensors each
robot is blind in, and :meth:`~FaultSchedule.link` for each delivery.

Determinism: the faults draw from their own generator,
``default_rng([seed, FAULT_STREAM])`` (``any: N`` when the schedule is
made, in fault-name order; link loss, duplication and reordering per
delivery, only while such a fault is in force), so a faulted run draws
nothing from the streams the fault-free run uses: the two traces are
equal, line for line, up to the step the first fault starts in.
Times become steps as the radio's latency does (``ceil(T / dt)``).

>>> from mapfocus.lang.faultspec import FaultSpec
>>> s = FaultSchedule((FaultSpec("down", "stop", start=0.1, duration=0.1,
...                              robots=("r1",)),), ["r0", "r1"], dt=0.05, seed=1)
>>> [s.update(t, {}, []) for t in range(1, 5)]
[[], ['fault start down stop r1'], [], ['fault end down']]
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mapfocus.lang.faultspec import FaultSpec, Trigger

__all__ = ["FAULT_STREAM", "FaultSchedule"]

#: The faults' generator stream of a scenario's seed (beside the layout's 0,
#: the radio's 1, GPS 2, range 3: see :mod:`mapfocus.sim.world`).
FAULT_STREAM = 4


@dataclass
class _Fault:
    """One fault and where it stands: its robots, and its steps (None: not yet known)."""

    spec: FaultSpec
    robots: tuple[str, ...]
    start: int | None
    end: int | None = None
    started: bool = False
    ended: bool = False
    seen: int = 0                       # trigger events counted so far
    matching: frozenset[str] = frozenset()  # robots matching a state trigger last step


def _steps(seconds: float, dt: float) -> int:
    return max(0, math.ceil(seconds / dt - 1e-9))


class FaultSchedule:
    """The faults of one run, started and ended step by step."""

    def __init__(self, faults: Sequence[FaultSpec], robot_ids: Sequence[str], *, dt: float,
                 seed: int) -> None:
        self.dt = dt
        self.ids = sorted(robot_ids)
        self.rng = np.random.default_rng([seed, FAULT_STREAM])
        self.faults: list[_Fault] = []
        for spec in sorted(faults, key=lambda f: f.name):
            robots = tuple(self.ids) if spec.every else (spec.robots or ())
            if spec.any is not None:  # drawn now, in name order: the same whatever happens
                picked = self.rng.choice(len(self.ids), size=spec.any, replace=False)
                robots = tuple(sorted(self.ids[int(k)] for k in picked))
            start = None if spec.start is None else _steps(spec.start, dt)
            self.faults.append(_Fault(spec, robots, start))
        #: Robots stopped now (read by the world, the radio and the team).
        self.halted: frozenset[str] = frozenset()
        #: Robots whose radio sends nothing now, with the reason the trace gives.
        self.mute: dict[str, str] = {}
        #: Robots whose radio receives nothing now, with the reason.
        self.deaf: dict[str, str] = {}
        #: Per robot, the sensors it is blind in now.
        self.blind: dict[str, frozenset[str]] = {}
        self._links: list[_Fault] = []
        #: Per partition in force: its name and each robot's group.
        self._cuts: dict[str, dict[str, int]] = {}
        self._running: dict[str, tuple[str | None, str | None]] = {}
        #: Whether any fault acts on links (the radio asks :meth:`link` then).
        self.has_links = any(f.kind in ("link", "partition") for f in faults)
        #: Whether any fault waits for a trigger (the world then reports who holds what).
        self.has_triggers = any(f.trigger is not None for f in faults)

    # -- what the team tells ---------------------------------------------------------
    def observe(self, robot_id: str, behaviour: str | None, role: str | None) -> None:
        """``robot_id`` now runs ``behaviour`` (in CB ``role``): what triggers match."""
        self._running[robot_id] = (behaviour, role)

    # -- stepping ------------------------------------------------------------------
    def update(self, tick: int, holding: Mapping[str, str | None],
               delivered: Sequence[str]) -> list[str]:
        """Start and end faults at ``tick``; ``holding`` is each robot's held
        item, ``delivered`` the robots that delivered one this step. The events."""
        events: list[str] = []
        changed = False
        for fault in self.faults:
            if fault.start is None and not fault.ended:
                self._watch(fault, tick, holding, delivered)
            if not fault.started and fault.start is not None and tick >= fault.start:
                fault.started, changed = True, True
                spec = fault.spec
                if spec.duration is not None:
                    fault.end = fault.start + max(1, _steps(spec.duration, self.dt))
                events.append(f"fault start {spec.name} {spec.kind} {self._whom(fault)}")
            if fault.started and not fault.ended and fault.end is not None and (
                    tick >= fault.end):
                fault.ended, changed = True, True
                events.append(f"fault end {fault.spec.name}")
        if changed:
            self._derive()
        return events

    def _watch(self, fault: _Fault, tick: int, holding: Mapping[str, str | None],
               delivered: Sequence[str]) -> None:
        """Count the trigger's events this step; the fault's start once it has its N-th."""
        trig = fault.spec.trigger
        if trig is None or fault.start is not None:
            return
        if trig.event == "deliver":
            hits = [r for r in delivered if self._matches(trig, r)]
        else:  # grip / start: the moment a robot comes to match (an edge)
            now = frozenset(r for r in self.ids if self._matches(trig, r) and (
                trig.event != "grip" or holding.get(r) is not None))
            hits = sorted(now - fault.matching)
            fault.matching = now
        for robot in hits:
            fault.seen += 1
            if fault.seen == trig.count:
                fault.start = tick + _steps(trig.delay, self.dt)
                if not fault.robots and fault.spec.kind in ("stop", "silence", "blind"):
                    fault.robots = (robot,)
                return

    def _matches(self, trig: Trigger, robot: str) -> bool:
        if trig.robot is not None and trig.robot != robot:
            return False
        behaviour, role = self._running.get(robot, (None, None))
        if trig.role is not None and role != trig.role:
            return False
        return trig.behaviour is None or behaviour == trig.behaviour

    def _whom(self, fault: _Fault) -> str:
        spec = fault.spec
        if spec.kind == "partition":
            return "|".join(",".join(g) for g in self._groups(spec))
        if spec.kind == "link":
            return (",".join(spec.senders or ("*",)) + "->"
                    + ",".join(spec.receivers or ("*",)))
        return ",".join(fault.robots) or "-"

    def _groups(self, spec: FaultSpec) -> list[tuple[str, ...]]:
        if spec.halves or spec.groups is None:
            half = (len(self.ids) + 1) // 2
            return [tuple(self.ids[:half]), tuple(self.ids[half:])]
        named = {r for g in spec.groups for r in g}
        rest = tuple(r for r in self.ids if r not in named)
        return [*spec.groups, *([rest] if rest else [])]

    def _derive(self) -> None:
        """The sets in force, from the faults that have started and not ended."""
        active = [f for f in self.faults if f.started and not f.ended]
        halted: set[str] = set()
        mute: dict[str, str] = {}
        deaf: dict[str, str] = {}
        blind: dict[str, set[str]] = {}
        for f in active:
            spec = f.spec
            for r in f.robots:
                if spec.kind == "stop":
                    halted.add(r)
                elif spec.kind == "silence":
                    if spec.radio in ("send", "both"):
                        mute.setdefault(r, f"fault {spec.name}")
                    if spec.radio in ("receive", "both"):
                        deaf.setdefault(r, f"fault {spec.name}")
                elif spec.kind == "blind" and spec.sensor is not None:
                    blind.setdefault(r, set()).add(spec.sensor)
        for r in sorted(halted):  # a stopped robot's radio is off too
            mute[r] = deaf[r] = "stopped"
        self.halted = frozenset(halted)
        self.mute, self.deaf = mute, deaf
        self.blind = {r: frozenset(s) for r, s in blind.items()}
        self._links = [f for f in active if f.spec.kind == "link"]
        self._cuts = {f.spec.name: {r: k for k, g in enumerate(self._groups(f.spec)) for r in g}
                      for f in active if f.spec.kind == "partition"}

    def keeps_grip(self, robot_id: str) -> bool:
        """Whether every stop in force on ``robot_id`` says ``keep_grip``."""
        stops = [f.spec for f in self.faults if f.started and not f.ended
                 and f.spec.kind == "stop" and robot_id in f.robots]
        return bool(stops) and all(s.keep_grip for s in stops)

    # -- the radio -----------------------------------------------------------------
    def link(self, sender: str, receiver: str) -> tuple[str | None, tuple[int, ...]]:
        """One delivery from ``sender`` to ``receiver`` under the link faults in
        force: the reason it is lost (None: it is not), and the extra steps of
        each copy that arrives (``(0,)``: once, on time). Draws, in fault-name
        order, only for the faults that apply and have a probability."""
        for name, group in self._cuts.items():
            if group.get(sender) != group.get(receiver):
                return f"fault {name}", ()
        extras = [0]
        for f in self._links:
            spec = f.spec
            if (spec.senders is not None and sender not in spec.senders) or (
                    spec.receivers is not None and receiver not in spec.receivers):
                continue
            if spec.loss > 0 and self.rng.random() < spec.loss:
                return f"fault {spec.name}", ()
            late = _steps(spec.delay, self.dt)
            extras = [e + late for e in extras]
            if spec.duplicate > 0 and self.rng.random() < spec.duplicate:
                extras.append(extras[-1])
            if spec.reorder > 0 and self.rng.random() < spec.reorder:
                window = max(1, _steps(spec.window, self.dt))
                extras[0] += int(self.rng.integers(1, window + 1))
        return None, tuple(extras)
