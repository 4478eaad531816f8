"""The robots' sensors in the pymunk simulator, as the paper equips each robot.

Every sensor is a :class:`~mapfocus.model.modeler.SensorProcessor`: ``read(t)``
acquires (quickly), ``interpret(reading, snapshot, t)`` turns the reading
into world-model changes; the runtime runs each sensor on its own period and
charges its ``latency`` to the interpretation only, so a slow camera never
delays the range scanners (the World Modeler's sensors run in parallel).

The camera and the range scanners are the model layer's
(:mod:`mapfocus.model.perception`), which interprets their readings the same
way for every world; this module gives them the simulator's half, the
acquisition (:func:`sensors_for`):

* camera (:func:`camera_frame`) -- items, the home area and robots within
  range and field of view; positions are measured relative to the robot and
  placed with its GPS fix (so GPS noise shows in the map). An item the model
  puts in view that the frame does not show is forgotten. The fast engine's
  camera (:func:`camera_frame_fast`) gives the same frame from the bodies
  the physics' grid puts within range.
* range scanners (:func:`range_scan`) -- ``count`` rays evenly around the
  perimeter that measure the distance to other robots only (not walls, not
  items); each hit becomes an ``obstacle`` object at the hit point
  (``<me>:range<k>``), a ray with no hit deletes its object. All robots'
  rays are cast in one numpy pass per step
  (:meth:`mapfocus.sim.world.SimWorld.range_scan`).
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
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING, TypeVar

from mapfocus.lang.rules import package_messages
from mapfocus.model.messages import Message, as_world_object
from mapfocus.model.modeler import Delete, Op, SensorProcessor, Upsert
from mapfocus.model.perception import (
    HOME_ID,
    Camera,
    CameraSpec,
    Frame,
    RangeScanners,
    Scan,
    Sighting,
    View,
)
from mapfocus.model.space import EVERYWHERE, Point, angle_diff
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.sim.physics import FastPhysics

if TYPE_CHECKING:
    from mapfocus.sim.world import SimRobot, SimWorld

__all__ = ["ENDS", "INTENTIONS", "RadioSensor", "camera_frame", "camera_frame_fast", "range_scan",
           "sensors_for"]


def sensors_for(robot: SimRobot) -> tuple[SensorProcessor, ...]:
    """``robot``'s camera, range scanners and radio receiver, in that order
    (no camera for a robot type declared ``camera: none``). In a scenario
    with faults, a camera or a ring a ``blind`` fault covers gives no reading
    (the world model keeps what it had)."""
    kind = robot.kind
    scan: Callable[[float], Scan | None] = lambda t: range_scan(robot)  # noqa: E731
    if robot.world.faults is not None:
        scan = _unless_blind(robot, "range", scan)
    ring = RangeScanners(robot.robot_id, scan, period=kind.range.period, radius=kind.radius)
    radio = RadioSensor(robot, robot.world.dt, keep=robot.world.scenario.radio.retention)
    if kind.camera is None:
        return (ring, radio)
    frame = camera_frame if robot.world.engine == "reference" else camera_frame_fast
    look: Callable[[float], Frame | None] = lambda t: frame(robot)  # noqa: E731
    if robot.world.faults is not None:
        look = _unless_blind(robot, "camera", look)
    camera = Camera(kind.camera, look, view=_view(robot))
    return (camera, ring, radio)


_R = TypeVar("_R")


def _unless_blind(robot: SimRobot, sensor: str,
                  read: Callable[[float], _R | None]) -> Callable[[float], _R | None]:
    """``read``, or no reading while a ``blind`` fault covers ``sensor``."""
    def guarded(t: float) -> _R | None:
        return None if robot.blind_to(sensor) else read(t)

    return guarded


def _camera(robot: SimRobot) -> CameraSpec:
    spec = robot.kind.camera
    assert spec is not None, "sensors_for gives a robot without a camera no camera"
    return spec


def _half_fov(robot: SimRobot) -> float:
    fov = _camera(robot).fov
    return math.inf if fov is None else fov / 2


def _in_cone(dx: float, dy: float, heading: float, reach: float, half_fov: float) -> bool:
    """Whether the offset ``(dx, dy)`` is within ``reach`` and ``half_fov`` of ``heading``.

    The simulator's own test (``hypot`` of the measured offset), kept apart
    from :meth:`~mapfocus.model.perception.CameraSpec.sees` so that the
    distances, and hence every trace, stay bit for bit what they were.
    """
    d = math.hypot(dx, dy)
    if d > reach:
        return False
    return d == 0.0 or half_fov >= math.pi or angle_diff(math.atan2(dy, dx), heading) <= half_fov


def _view(robot: SimRobot) -> View:
    reach, half = _camera(robot).range, _half_fov(robot)

    def view(pose: Point, heading: float, where: Point) -> bool:
        return _in_cone(where.x - pose.x, where.y - pose.y, heading, reach, half)

    return view


def camera_frame(robot: SimRobot) -> Frame:
    """What ``robot``'s camera sees now: ground truth within range and field of
    view, measured relative to the robot and placed with its GPS fix."""
    world, me = robot.world, robot.robot_id
    tx, ty = world.true_position(me)
    fix, heading = robot.fix, robot.heading
    reach, half = _camera(robot).range, _half_fov(robot)
    seen: list[Sighting] = []

    def at(x: float, y: float) -> Point:  # measured relative, placed by the fix
        return Point(fix.x + (x - tx), fix.y + (y - ty))

    for item, (x, y, holder) in world.item_states().items():
        if _in_cone(x - tx, y - ty, heading, reach, half):
            seen.append(Sighting("item", item, at(x, y), {"held_by": holder}))
    for other, (x, y, h, held) in world.robot_states().items():
        if other != me and _in_cone(x - tx, y - ty, heading, reach, half):
            seen.append(Sighting("robot", other, at(x, y), {"heading": h, "holding": held,
                                                            **_teammate(world, other)}))
    (x0, y0, x1, y1) = world.home_box
    cx, cy, half_side = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2
    inside = x0 <= tx <= x1 and y0 <= ty <= y1
    if inside or _in_cone(cx - tx, cy - ty, heading, reach + half_side * math.sqrt(2), half):
        seen.append(Sighting("home", HOME_ID, at(cx, cy), {"radius": half_side}))
    return Frame(fix, heading, tuple(seen))


def camera_frame_fast(robot: SimRobot) -> Frame:
    """:func:`camera_frame`, the same frame, from the candidates of the grid only.

    The reference reads every item and every robot of the world for every
    frame (quadratic in the team); here the physics' grid
    (:meth:`~mapfocus.sim.physics.FastPhysics.near`) names the bodies that
    may be within the camera's range, each kind in the reference's order
    (items as the physics holds them, robots by id), and the reference's
    own test (:func:`_in_cone`) on the same doubles decides. A body the grid
    leaves out is beyond the range, so the reference would not have shown it.
    The candidates come with their positions (:meth:`FastPhysics.near_rows`,
    the doubles :meth:`~FastPhysics.item_position` gives), and for the items,
    the many, :func:`_in_cone` is written out in the loop: the same
    operations in the same order (``angle_diff`` too), NaN refused as there.
    """
    world, me = robot.world, robot.robot_id
    physics = world.physics
    tx, ty = world.true_position(me)
    fix, heading = robot.fix, robot.heading
    reach, half = _camera(robot).range, _half_fov(robot)
    seen: list[Sighting] = []

    def at(x: float, y: float) -> Point:  # measured relative, placed by the fix
        return Point(fix.x + (x - tx), fix.y + (y - ty))

    assert isinstance(physics, FastPhysics), "the fast camera needs the fast physics"
    items, robots = physics.near_rows(tx, ty, reach)
    # _in_cone's test, written out (a call per candidate costs more than the
    # test): the same operations on the same doubles, the distance cut first.
    hypot, atan2, pi, tau, fmod = math.hypot, math.atan2, math.pi, 2.0 * math.pi, math.fmod
    wide = half >= pi
    holder = world.holder
    for item, x, y in items:
        dx, dy = x - tx, y - ty
        d = hypot(dx, dy)
        if d > reach:
            continue
        if not (d == 0.0 or wide):
            a = fmod(abs(atan2(dy, dx) - heading), tau)  # angle_diff, written out
            if not (tau - a if a > pi else a) <= half:  # not '>': NaN is out, as there
                continue
        seen.append(Sighting("item", item, at(x, y), {"held_by": holder(item)}))
    for other, x, y in robots:
        if other == me:
            continue
        if _in_cone(x - tx, y - ty, heading, reach, half):
            mate = world.robot(other)
            seen.append(Sighting("robot", other, at(x, y), {"heading": mate.heading,
                                                            "holding": mate.held,
                                                            **_teammate(world, other)}))
    (x0, y0, x1, y1) = world.home_box
    cx, cy, half_side = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2
    inside = x0 <= tx <= x1 and y0 <= ty <= y1
    if inside or _in_cone(cx - tx, cy - ty, heading, reach + half_side * math.sqrt(2), half):
        seen.append(Sighting("home", HOME_ID, at(cx, cy), {"radius": half_side}))
    return Frame(fix, heading, tuple(seen))


def _teammate(world: SimWorld, robot_id: str) -> dict[str, object]:
    """``robot_id``'s type and capabilities, from the team's roster (the scenario)."""
    return world.teammates[robot_id]


def range_scan(robot: SimRobot) -> Scan:
    """``robot``'s ring of range scanners now (with its noise), from its GPS fix."""
    distances, angles = robot.world.range_scan(robot.robot_id)
    return Scan(robot.fix, tuple(zip(angles, distances, strict=True)))


#: What a message says its sender intends, and the messages that end it: the
#: ``intention:`` declarations of the package's messages (rules/messages.yaml).
INTENTIONS = {kind: m.intention for kind, m in package_messages().message_types.items()
              if m.intention is not None and not m.intention.ends}
ENDS = tuple(kind for kind, m in package_messages().message_types.items()
             if m.intention is not None and m.intention.ends)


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
    attrs = {"sender": m.sender, "addressee": "*" if m.broadcast else m.addressee,
             "concerns": what.concerned(m), "kind": what.kind}
    return [Upsert(WorldObject(oid, "intention", where, attrs, timestamp=m.sent_at,
                               source=f"robot:{m.sender}"))]


class RadioSensor:
    """Received messages, once each, as ``communication`` objects; a message
    that carries its sender's ``position`` also places that ``robot`` there
    (told, source ``robot:<id>``). Messages older than ``keep`` s (the
    scenario's ``radio.retention``, 30 by default; age from when a message was
    sent) leave the world model, so it does not grow with the traffic."""

    name = "radio"
    latency = 0.0

    def __init__(self, robot: SimRobot, period: float, *, keep: float = 30.0) -> None:
        self.robot, self.period, self.keep = robot, period, keep
        self._cursor = 0
        self._held: deque[tuple[float, str]] = deque()  # (sent at, object id), oldest first

    def read(self, t: float) -> tuple[Message, ...] | None:
        inbox, cursor = self.robot.inbox, self._cursor
        # Nothing new (most steps): no slice, no tuple; the same answer.
        new = tuple(inbox[cursor:]) if len(inbox) > cursor else ()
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
                ops.append(Upsert(WorldObject(m.sender, "robot", told,
                                              _teammate(self.robot.world, m.sender),
                                              timestamp=m.sent_at, source=f"robot:{m.sender}")))
        return ops
