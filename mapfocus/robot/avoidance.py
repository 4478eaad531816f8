"""Obstacle avoidance between robots, from the range scanners.

A reflex under every motion command, as in motor-schema architectures: the
behaviours say where to go; :class:`AvoidingAdapter` wraps the robot's
adapter and bends each :meth:`drive` command away from what the range
scanners report. The scanners see other robots only (not walls): each hit is
an ``obstacle`` object in the focused map (source ``sensor:range``), at the
point of the other robot's surface the ray met.

The rule, for each fresh hit within ``gap`` m of my surface, with ``u`` the
unit vector toward it and ``w = 1 - clearance / gap`` (1 at contact, 0 at the
edge of the zone): the part of the command that approaches the hit is
removed in proportion ``w``, and a sideways part of the same size is added,
always to the right of ``u``, so that two robots meeting head-on both turn
the same way and pass. The result is never faster than the command, and a
command that moves away from every hit is left as it is.

>>> from mapfocus.model.space import Point
>>> bend((0.4, 0.0), Point(0, 0), 0.15, [Point(0.25, 0.0)], gap=0.2)  # 0.1 m ahead
(0.2, -0.2)
>>> bend((-0.4, 0.0), Point(0, 0), 0.15, [Point(0.25, 0.0)], gap=0.2)  # moving away
(-0.4, 0.0)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.messages import Message
from mapfocus.model.modeler import SensorProcessor
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Point
from mapfocus.robot.adapter import RobotAdapter

__all__ = ["RANGE_SOURCE", "AvoidingAdapter", "bend"]

#: Where the range scanners' hits come from.
RANGE_SOURCE = "sensor:range"


def bend(command: tuple[float, float], pose: Point, radius: float, hits: Iterable[Point], *,
         gap: float) -> tuple[float, float]:
    """The command ``(vx, vy)`` bent away from ``hits`` (points on other
    robots' surfaces) by a robot of ``radius`` at ``pose``."""
    vx, vy = command
    speed = math.hypot(vx, vy)
    if speed == 0.0 or gap <= 0.0:
        return command
    for hit in hits:
        dx, dy = hit.x - pose.x, hit.y - pose.y
        d = math.hypot(dx, dy)
        clearance = d - radius
        if d == 0.0 or clearance >= gap:
            continue
        ux, uy = dx / d, dy / d
        toward = vx * ux + vy * uy
        if toward <= 0.0:
            continue
        w = min(1.0, 1.0 - clearance / gap)
        vx, vy = vx - w * toward * ux, vy - w * toward * uy
        vx, vy = vx + w * toward * uy, vy - w * toward * ux  # to the right of u
    new = math.hypot(vx, vy)
    if new > speed:
        vx, vy = vx * speed / new, vy * speed / new
    return (round(vx, 12), round(vy, 12))


class AvoidingAdapter:
    """A :class:`~mapfocus.robot.adapter.RobotAdapter` whose :meth:`drive` avoids the
    robots the range scanners see (hits no older than ``max_age`` s)."""

    def __init__(self, inner: RobotAdapter, focused_map: FocusedMap, *, radius: float,
                 gap: float, max_age: float = 0.25) -> None:
        self.inner, self.focused_map = inner, focused_map
        self.robot_id = inner.robot_id
        self.radius, self.gap, self.max_age = radius, gap, max_age

    def hits(self) -> list[Point]:
        """Fresh range-scanner hits in the focused map, by id."""
        now = self.inner.now()
        return [o.location for o in sorted(self.focused_map.of_type("obstacle"),
                                           key=lambda o: o.id)
                if o.source == RANGE_SOURCE and isinstance(o.location, Point)
                and now - o.timestamp <= self.max_age]

    def drive(self, vx: float, vy: float) -> None:
        if (vx != 0.0 or vy != 0.0) and self.gap > 0.0:
            vx, vy = bend((vx, vy), self.inner.state().pose, self.radius, self.hits(),
                          gap=self.gap)
        self.inner.drive(vx, vy)

    def sensors(self) -> Sequence[SensorProcessor]:
        return self.inner.sensors()

    def state(self) -> RobotState:
        return self.inner.state()

    def now(self) -> float:
        return self.inner.now()

    def grip(self) -> bool:
        return self.inner.grip()

    def release(self) -> None:
        self.inner.release()

    def send(self, message: Message) -> None:
        self.inner.send(message)
