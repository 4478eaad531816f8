"""The robots' sensors in the pymunk simulator, as the paper equips each robot.

Every sensor is a :class:`~mapfocus.model.modeler.SensorProcessor`: ``read(t)``
acquires (quickly), ``interpret(reading, snapshot, t)`` turns the reading
into world-model changes; the runtime runs each sensor on its own period and
charges its ``latency`` to the interpretation only, so a slow camera never
delays the range scanners (the World Modeler's sensors run in parallel).

* :class:`Camera` -- camera and frame grabber: items, the home area and
  robots within range and field of view; positions are measured relative to
  the robot and placed with its GPS fix (so GPS noise shows in the map). An
  item the model puts in view that the frame does not show is forgotten.
* :class:`RangeScanners` -- ``count`` rays evenly around the perimeter that
  measure the distance to other robots only (not walls, not items); each
  hit becomes an ``obstacle`` object at the hit point (``<me>:range<k>``),
  a ray with no hit deletes its object. All robots' rays are cast in one
  numpy pass per step (:meth:`mapfocus.sim.world.SimWorld.range_scans`).
* :class:`RadioSensor` -- the communication device's receiver: every
  delivered message, once, as a ``communication`` object located EveryWhere;
  what the handshake messages declare becomes the sender's ``intention``
  object, located where the sender was (and a message's beacon position
  places its sender's ``robot`` object).

The GPS-like device and the gripper's caught-something sensor are read
through :meth:`~mapfocus.sim.world.SimRobot.state` (pose and held item).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mapfocus.model.messages import Message, as_world_object
from mapfocus.model.modeler import Delete, Op, Upsert
from mapfocus.model.space import EVERYWHERE, Point, angle_diff
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.sim.kinematic import HOME_ID, Frame, Sighting

if TYPE_CHECKING:
    from mapfocus.sim.world import SimRobot

class Camera:
    """Recognises items, the home area and robots in its field of view."""

    name = "camera"

    def __init__(self, robot: SimRobot) -> None:
        spec = robot.kind.camera
        self.robot = robot
        self.period, self.latency = spec.period, spec.latency
        self.range, self.half_fov = spec.range, math.radians(spec.fov) / 2
        self.forget = spec.forget

    def _visible(self, dx: float, dy: float, heading: float, reach: float) -> bool:
        d = math.hypot(dx, dy)
        if d > reach:
            return False
        return d == 0.0 or self.half_fov >= math.pi or \
            angle_diff(math.atan2(dy, dx), heading) <= self.half_fov

    def read(self, t: float) -> Frame:
        world, me = self.robot.world, self.robot.robot_id
        tx, ty = world.true_position(me)
        fix, heading = self.robot.fix, self.robot.heading
        seen: list[Sighting] = []

        def at(x: float, y: float) -> Point:  # measured relative, placed by the fix
            return Point(fix.x + (x - tx), fix.y + (y - ty))

        for item, (x, y, holder) in world.item_states().items():
            if self._visible(x - tx, y - ty, heading, self.range):
                seen.append(Sighting("item", item, at(x, y), {"held_by": holder}))
        for other, (x, y, h, held) in world.robot_states().items():
            if other != me and self._visible(x - tx, y - ty, heading, self.range):
                seen.append(Sighting("robot", other, at(x, y), {"heading": h, "holding": held}))
        (x0, y0, x1, y1) = world.home_box
        cx, cy, half = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2
        inside = x0 <= tx <= x1 and y0 <= ty <= y1
        if inside or self._visible(cx - tx, cy - ty, heading, self.range + half * math.sqrt(2)):
            seen.append(Sighting("home", HOME_ID, at(cx, cy), {"radius": half}))
        return Frame(fix, heading, tuple(seen))

    def interpret(self, reading: Frame, world: Snapshot, t: float) -> Iterable[Op]:
        ops: list[Op] = [Upsert(WorldObject(s.id, s.type, s.location, s.attributes,
                                            timestamp=t, source="sensor:camera"))
                         for s in reading.seen]
        seen = {s.id for s in reading.seen}
        for oid in sorted(world):
            obj = world[oid]
            loc = obj.location
            if obj.type in self.forget and oid not in seen and isinstance(loc, Point) and \
                    self._visible(loc.x - reading.pose.x, loc.y - reading.pose.y,
                                  reading.heading, self.range):
                ops.append(Delete(oid, missing_ok=True))
        return ops


@dataclass(frozen=True)
class Scan:
    """One reading of the ring: the fix, and each ray's (angle, distance or inf)."""

    pose: Point
    rays: tuple[tuple[float, float], ...]


class RangeScanners:
    """The ring of range scanners: distances to other robots along each ray."""

    name = "range"

    def __init__(self, robot: SimRobot) -> None:
        spec = robot.kind.range
        self.robot = robot
        self.period, self.latency = spec.period, 0.0

    def read(self, t: float) -> Scan:
        distances, angles = self.robot.world.range_scan(self.robot.robot_id)
        return Scan(self.robot.fix, tuple(zip(angles, distances, strict=True)))

    def interpret(self, reading: Scan, world: Snapshot, t: float) -> Iterable[Op]:
        me, r = self.robot.robot_id, self.robot.kind.radius
        ops: list[Op] = []
        for k, (angle, d) in enumerate(reading.rays):
            oid = f"{me}:range{k}"
            if math.isinf(d):
                if oid in world:
                    ops.append(Delete(oid, missing_ok=True))
                continue
            reach = r + d
            where = Point(reading.pose.x + reach * math.cos(angle),
                          reading.pose.y + reach * math.sin(angle))
            ops.append(Upsert(WorldObject(oid, "obstacle", where, {"radius": 0.0},
                                          timestamp=t, source="sensor:range")))
        return ops


#: What a message says its sender intends (the handshake of :mod:`mapfocus.robot.protocol`).
INTENTIONS = {"help_call": "carry", "answer_yes": "support", "confirm": "lead"}
#: Messages that end the sender's declared intention.
ENDS = ("release", "dismiss", "answer_no")


def _intention(m: Message) -> list[Op]:
    """The sender's intention, as one ``intention`` object per robot
    (``intent:<sender>``), located where the sender said it was: a call means
    "I will carry ``concerns``", a yes "I will support the caller", a confirm
    "I lead, with you"; a release, dismissal or no ends it."""
    oid = f"intent:{m.sender}"
    if m.kind in ENDS:
        return [Delete(oid, missing_ok=True)]
    what = INTENTIONS.get(m.kind)
    if what is None:
        return []
    pos = m.fields.get("position")
    where = Point(float(pos[0]), float(pos[1])) if isinstance(pos, tuple | list) \
        and len(pos) >= 2 else EVERYWHERE
    concerns = m.fields.get("concerns") if m.kind == "help_call" else m.addressee
    attrs = {"sender": m.sender, "addressee": "*" if m.broadcast else m.addressee,
             "concerns": concerns, "kind": what}
    return [Upsert(WorldObject(oid, "intention", where, attrs, timestamp=m.sent_at,
                               source=f"robot:{m.sender}"))]


class RadioSensor:
    """Received messages, once each, as ``communication`` objects; a message
    that carries its sender's ``position`` also places that ``robot`` there
    (told, source ``robot:<id>``). Messages older than ``keep`` s leave the
    world model, so it does not grow with the traffic."""

    name = "radio"
    latency = 0.0

    def __init__(self, robot: SimRobot, period: float, *, keep: float = 30.0) -> None:
        self.robot, self.period, self.keep = robot, period, keep
        self._cursor = 0
        self._held: deque[tuple[float, str]] = deque()  # (sent at, object id), oldest first

    def read(self, t: float) -> tuple[Message, ...] | None:
        inbox = self.robot.inbox
        new = tuple(inbox[self._cursor:])
        self._cursor = len(inbox)
        if not new and not (self._held and self._held[0][0] < t - self.keep):
            return None
        return new

    def interpret(self, reading: tuple[Message, ...], world: Snapshot, t: float) -> Iterable[Op]:
        ops: list[Op] = []
        while self._held and self._held[0][0] < t - self.keep:
            ops.append(Delete(self._held.popleft()[1], missing_ok=True))
        for m in reading:
            obj = as_world_object(m)
            ops.append(Upsert(obj))
            self._held.append((m.sent_at, obj.id))
            ops += _intention(m)
            pos = m.fields.get("position")
            if isinstance(pos, tuple | list) and len(pos) >= 2 and m.sender != self.robot.robot_id:
                told = Point(float(pos[0]), float(pos[1]))
                ops.append(Upsert(WorldObject(m.sender, "robot", told, timestamp=m.sent_at,
                                              source=f"robot:{m.sender}")))
        return ops
