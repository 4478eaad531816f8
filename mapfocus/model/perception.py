"""What a robot's camera and range scanners report, and what the World Modeler makes of it.

A sensor processor (:class:`~mapfocus.model.modeler.SensorProcessor`) has two
halves. ``read(t)`` *acquires*: it asks the world (a simulator's ground truth,
or a real device) what the sensor sees now. ``interpret(reading, snapshot, t)``
turns that reading into world-model operations. The first half belongs to
each world, because only the world knows its geometry; the second half is
the same whatever world produced the reading, so it is written once, here:

* a camera reading is a :class:`Frame`: the pose it was taken from and the
  :class:`Sighting` s in it (items, robots, the home area ``HOME_ID``).
  :class:`Camera` upserts every sighting and *forgets* (deletes) the objects
  of its ``forget`` types that the world model puts in view but the frame
  does not show: they were taken away, or delivered (section 3.1 lets a
  sensor consult the world model);
* a range-scanner reading is either a :class:`Scan` (a ring of rays, each a
  distance or ``inf``: what real range scanners measure; every hit becomes an
  ``obstacle`` at the hit point) or a tuple of :class:`Sighting` s (an ideal
  scanner that also tells which robot it hit). :class:`RangeScanners`
  interprets both.

Each world hands these classes a *look* function, its half: ``look(t)``
returns the reading (or None when there is nothing to report).

>>> frame = Frame(Point(0, 0), 0.0, (Sighting("item", "i1", Point(1, 0)),))
>>> camera = Camera(CameraSpec(fov=math.radians(90)), look=lambda t: frame)
>>> [type(op).__name__ + " " + getattr(op, "obj").id for op in camera.interpret(
...     camera.read(0.0), Snapshot({}, 0), 0.0)]
['Upsert i1']

The camera's field of view is in radians here and everywhere inside the
library; scenario files give it in degrees, converted once when a scenario
is loaded (:mod:`mapfocus.lang.scenario`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from operator import itemgetter
from types import MappingProxyType

from mapfocus.model.modeler import Delete, Op, Upsert
from mapfocus.model.space import Point, angle_diff, bearing, distance2d
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject

__all__ = [
    "DEFAULT_FOV_DEGREES",
    "HOME_ID",
    "Camera",
    "CameraSpec",
    "Frame",
    "RangeScanners",
    "Scan",
    "Sighting",
    "View",
    "teammate_attributes",
]

#: The id of the home area's world object.
HOME_ID = "home"
#: A scenario camera's full field of view unless its file says otherwise
#: (degrees, the unit files use; :class:`CameraSpec` holds radians).
DEFAULT_FOV_DEGREES = 120.0


def teammate_attributes(robot_type: str | None,
                        capabilities: Sequence[str]) -> dict[str, object]:
    """What a sensed robot object says of the teammate it is: its robot type
    and the capabilities the scenario declares for that type, as the built-in
    ``robot`` type's ``robot_type`` and ``capabilities`` attributes.

    Every sensor that places a ``robot`` object adds them (camera sightings,
    message beacons, ideal range scanners), so that the object keeps them
    whichever sensor updated it last; a robot knows its team's roster (ids and
    types, from the scenario), so recognising a robot tells its type.
    ``capabilities`` is one string of sorted, space-separated names (``""``
    for none), which conditions test with ``has(capabilities, "gripper")``.

    >>> teammate_attributes("scout", ("gripper", "camera"))
    {'robot_type': 'scout', 'capabilities': 'camera gripper'}
    """
    return {"robot_type": robot_type, "capabilities": " ".join(sorted(capabilities))}


# -- readings ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Sighting:
    """One thing a camera or an ideal range scanner recognised: its type,
    id, where it is (room frame) and what was seen of it."""

    type: str
    id: str
    location: Point
    attributes: Mapping[str, object] = field(default_factory=dict)


@dataclass(frozen=True)
class Frame:
    """One camera frame: where the robot was looking from, and what it saw."""

    pose: Point
    heading: float
    seen: tuple[Sighting, ...]


@dataclass(frozen=True)
class Scan:
    """One reading of a ring of range scanners: the pose it was taken from
    and, per ray, ``(angle, distance)`` -- the angle in the room frame (rad),
    the distance (m) from the robot's edge to the first hit, ``inf`` if none."""

    pose: Point
    rays: tuple[tuple[float, float], ...]


#: ``view(pose, heading, where)``: whether a camera at ``pose`` looking along
#: ``heading`` has ``where`` in view (the world's own geometry).
View = Callable[[Point, float, Point], bool]


# -- the camera --------------------------------------------------------------------------
@dataclass(frozen=True)
class CameraSpec:
    """A camera and its frame grabber.

    It recognises items, the home area and robots within ``range`` m and
    within ``fov`` radians (the full angle around the heading; None sees all
    round), takes a frame every ``period`` s and needs ``latency`` s to
    interpret one (in parallel with the other sensors). Objects of the
    ``forget`` types that the world model puts in view but a frame does not
    show are deleted.

    >>> spec = CameraSpec(range=3.0, fov=math.radians(90))
    >>> spec.sees(Point(0, 0), 0.0, Point(2, 1)), spec.sees(Point(0, 0), 0.0, Point(1, 2))
    (True, False)
    >>> CameraSpec().fov_degrees
    120.0
    """

    period: float = 0.2
    latency: float = 0.2
    range: float = 3.0
    fov: float | None = math.radians(DEFAULT_FOV_DEGREES)
    forget: tuple[str, ...] = ("item",)

    def sees(self, pose: Point, heading: float, where: Point, *,
             reach: float | None = None) -> bool:
        """Whether ``where`` is within ``reach`` (default: the range) and the
        field of view of a camera at ``pose`` looking along ``heading``."""
        if distance2d(pose, where) > (self.range if reach is None else reach):
            return False
        return self.fov is None or pose == where or \
            angle_diff(bearing(pose, where), heading) <= self.fov / 2

    @property
    def fov_degrees(self) -> float:
        """The field of view in degrees, as a file writes it: the shortest
        decimal whose radians are :attr:`fov` (a degrees -> radians -> degrees
        round trip alone can miss the last bit: 120 comes back as
        119.99999999999999); 360 when the camera sees all round."""
        if self.fov is None:
            return 360.0
        degrees = math.degrees(self.fov)
        for digits in range(1, 18):
            shortest = float(f"{degrees:.{digits}g}")
            if math.radians(shortest) == self.fov:
                return shortest
        return degrees  # pragma: no cover - some 17-digit decimal always maps back


class Camera:
    """A camera as a sensor processor: ``look(t)`` (the world's) grabs a
    :class:`Frame`; :meth:`interpret` is the same for every world.

    ``view`` is the world's own test of what is in view, used to forget; by
    default the spec's (:meth:`CameraSpec.sees`).
    """

    name = "camera"

    def __init__(self, spec: CameraSpec, look: Callable[[float], Frame | None], *,
                 view: View | None = None) -> None:
        self.spec = spec
        self.period, self.latency = spec.period, spec.latency
        self._look = look
        self._view: View = spec.sees if view is None else view

    def read(self, t: float) -> Frame | None:
        return self._look(t)

    def interpret(self, reading: Frame, world: Snapshot, t: float) -> list[Op]:
        """Upsert what the frame shows, then forget what it should show and does not."""
        ops: list[Op] = [_upsert(s, t, "sensor:camera") for s in reading.seen]
        forget = self.spec.forget
        if not forget:
            return ops
        seen = {s.id for s in reading.seen}
        # The candidates first (pure tests), then the view test on them in id
        # order: the same view calls in the same order as testing every id in
        # sorted order, without sorting (and looking up) the whole model.
        candidates: list[tuple[str, Point]] = []
        for oid, obj in zip(world, world.serial(), strict=True):
            where = obj.location
            if obj.type in forget and oid not in seen and isinstance(where, Point):
                candidates.append((oid, where))
        candidates.sort()  # by id alone (ids are unique): the same ops in the same order
        view, pose, heading = self._view, reading.pose, reading.heading
        for oid, where in candidates:
            if view(pose, heading, where):
                ops.append(Delete(oid, missing_ok=True))
        return ops


# -- the range scanners ------------------------------------------------------------------
class RangeScanners:
    """Range scanners as a sensor processor: ``look(t)`` (the world's) measures.

    A :class:`Scan` (rays) becomes one ``obstacle`` object per ray that hit,
    ``<owner>:range<k>`` placed ``radius + distance`` from the pose along the
    ray (the rays start at the robot's edge), and a ray that hit nothing
    deletes its object. A tuple of :class:`Sighting` s (an ideal scanner
    that recognises robots) upserts each sighting.

    >>> ring = RangeScanners("r1", lambda t: None, period=0.05, radius=0.5)
    >>> ops = ring.interpret(Scan(Point(0, 0), ((0.0, 1.0), (math.pi, math.inf))),
    ...                      Snapshot({}, 0), 0.0)
    >>> [(op.obj.id, op.obj.type, op.obj.location) for op in ops]
    [('r1:range0', 'obstacle', Point(1.5, 0, 0))]
    """

    name = "range"

    def __init__(self, owner: str, look: Callable[[float], Scan | Sequence[Sighting] | None], *,
                 period: float, latency: float = 0.0, radius: float = 0.0) -> None:
        self.owner, self.radius = owner, radius
        self.period, self.latency = period, latency
        self._look = look
        self._ids: tuple[str, tuple[str, ...]] = (owner, ())  # (owner, id of ray k)

    def _ray_ids(self, rays: int) -> tuple[str, ...]:
        """``<owner>:range<k>`` for ``k < rays``, made once (a scan comes 20 times a second)."""
        owner, ids = self._ids
        if owner != self.owner or len(ids) < rays:
            owner = self.owner
            ids = tuple(f"{owner}:range{k}" for k in range(rays))
            self._ids = (owner, ids)
        return ids

    def read(self, t: float) -> Scan | Sequence[Sighting] | None:
        return self._look(t)

    def interpret(self, reading: Scan | Sequence[Sighting], world: Snapshot,
                  t: float) -> list[Op]:
        if not isinstance(reading, Scan):
            return [_upsert(s, t, "sensor:range") for s in reading]
        ops: list[Op] = []
        rays = reading.rays
        ids = self._ray_ids(len(rays))
        isinf, cos, sin = math.isinf, math.cos, math.sin
        present = world.keys()  # the same answers as ``in world``, asked in C
        # The usual scan: no ray hit and no ray's object to delete. The loop
        # below would give no operation; found in C (map, all, isdisjoint).
        if all(map(isinf, map(_DISTANCE, rays))) and \
                present.isdisjoint(ids if len(ids) == len(rays) else ids[:len(rays)]):
            return ops
        radius, x, y = self.radius, reading.pose.x, reading.pose.y
        for k, (angle, d) in enumerate(rays):
            oid = ids[k]
            if isinf(d):
                if oid in present:
                    ops.append(Delete(oid, missing_ok=True))
                continue
            reach = radius + d
            where = Point(x + reach * cos(angle), y + reach * sin(angle))
            ops.append(Upsert(WorldObject(oid, "obstacle", where, _OBSTACLE,
                                          timestamp=t, source="sensor:range")))
        return ops


#: A ray's distance: ``(angle, distance)[1]``.
_DISTANCE = itemgetter(1)

#: Every hit's attributes: one read-only mapping shared by all (a WorldObject
#: keeps a read-only mapping as it is, so no dict is copied per hit).
_OBSTACLE: Mapping[str, object] = MappingProxyType({"radius": 0.0})


def _upsert(s: Sighting, t: float, source: str) -> Upsert:
    return Upsert(WorldObject(s.id, s.type, s.location, s.attributes, timestamp=t,
                              source=source))

