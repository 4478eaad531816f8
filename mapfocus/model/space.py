"""The generalized space ``GS = R^3 ∪ {EveryWhere}`` (section 4.1 of the paper).

Physical objects (robots, items, the home area) have a :class:`Point` in R^3;
2D points are points with ``z = 0``. Intentions and messages are not at a
point: they "affect the whole environment" and are located at the single
value :data:`EVERYWHERE`.

Geometry on EVERYWHERE is total and documented, never an accident:

* :func:`distance` to or from EVERYWHERE is ``math.inf`` (also from EVERYWHERE
  to itself): it is never *near* anything by distance;
* :func:`within` is always False when either side is EVERYWHERE, whatever the
  radius, even ``math.inf``; an EveryWhere object is local only when its
  type's metric says so (the ``everywhere`` metric);
* :func:`bearing` from or to EVERYWHERE is ``math.nan``;
* asking EVERYWHERE for coordinates raises :class:`~mapfocus.errors.GeometryError`.

>>> p, q = Point(0, 0), Point(3, 4)
>>> distance(p, q)
5.0
>>> distance(p, EVERYWHERE)
inf
>>> within(p, q, 5.0), within(p, EVERYWHERE, math.inf)
(True, False)
>>> EVERYWHERE is Everywhere()
True
"""

from __future__ import annotations

import math
from typing import Final, NamedTuple, TypeAlias

from mapfocus.errors import GeometryError

__all__ = [
    "EVERYWHERE",
    "Everywhere",
    "Location",
    "Point",
    "angle_diff",
    "as_location",
    "bearing",
    "distance",
    "distance2d",
    "is_everywhere",
    "within",
]


class Point(NamedTuple):
    """A point of R^3; ``Point(x, y)`` is the 2D point ``(x, y, 0)``."""

    x: float
    y: float
    z: float = 0.0

    @property
    def coords(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.z)

    def __repr__(self) -> str:
        return f"Point({self.x:g}, {self.y:g}, {self.z:g})"


class Everywhere:
    """The type of :data:`EVERYWHERE`; it has exactly one instance."""

    _instance: Everywhere | None = None
    __slots__ = ()

    def __new__(cls) -> Everywhere:
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return "EVERYWHERE"

    def __reduce__(self) -> str:
        # Unpickles to the same singleton, so `is EVERYWHERE` survives processes.
        return "EVERYWHERE"

    @property
    def coords(self) -> tuple[float, float, float]:
        raise GeometryError("EVERYWHERE has no coordinates")


#: The symbol added to R^3: where messages and intentions are located.
EVERYWHERE: Final = Everywhere()

Location: TypeAlias = Point | Everywhere


def is_everywhere(loc: Location) -> bool:
    """True for :data:`EVERYWHERE`.

    >>> is_everywhere(EVERYWHERE), is_everywhere(Point(1, 2))
    (True, False)
    """
    return loc is EVERYWHERE


def as_location(value: Location | tuple[float, ...] | list[float] | str) -> Location:
    """Coerce ``(x, y)``, ``(x, y, z)``, a Point or ``"everywhere"`` to a Location.

    >>> as_location((1, 2))
    Point(1, 2, 0)
    >>> as_location("everywhere")
    EVERYWHERE
    """
    if isinstance(value, Point | Everywhere):
        return value
    if isinstance(value, str):
        if value.lower() == "everywhere":
            return EVERYWHERE
        raise GeometryError(f"not a location: {value!r}")
    coords = [float(c) for c in value]
    if len(coords) not in (2, 3):
        raise GeometryError(f"a point has 2 or 3 coordinates, got {len(coords)}")
    return Point(*coords)


def distance(a: Location, b: Location) -> float:
    """Euclidean distance in R^3; ``inf`` if either side is EVERYWHERE."""
    if isinstance(a, Everywhere) or isinstance(b, Everywhere):
        return math.inf
    dx, dy, dz = a.x - b.x, a.y - b.y, a.z - b.z
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def distance2d(a: Location, b: Location) -> float:
    """Distance in the (x, y) plane, ignoring z; ``inf`` for EVERYWHERE.

    >>> distance2d(Point(0, 0, 5), Point(3, 4, -2))
    5.0
    """
    if isinstance(a, Everywhere) or isinstance(b, Everywhere):
        return math.inf
    dx, dy = a.x - b.x, a.y - b.y
    return math.sqrt(dx * dx + dy * dy)


def within(a: Location, b: Location, radius: float, *, dims: int = 3) -> bool:
    """True when ``a`` and ``b`` are at most ``radius`` apart (2 or 3 dims).

    The comparison is on squared distances, exactly as the vectorised metrics
    compute it, so scalar and numpy answers agree bit for bit at the boundary.
    Always False when either side is EVERYWHERE.
    """
    if isinstance(a, Everywhere) or isinstance(b, Everywhere):
        return False
    dx, dy = a.x - b.x, a.y - b.y
    d2 = dx * dx + dy * dy
    if dims == 3:
        dz = a.z - b.z
        d2 = d2 + dz * dz
    return d2 <= radius * radius


def bearing(origin: Location, target: Location) -> float:
    """Angle (radians, in [-pi, pi]) of ``target`` seen from ``origin`` in the
    (x, y) plane; ``nan`` if either side is EVERYWHERE.

    >>> round(bearing(Point(0, 0), Point(0, 1)), 6)
    1.570796
    """
    if isinstance(origin, Everywhere) or isinstance(target, Everywhere):
        return math.nan
    return math.atan2(target.y - origin.y, target.x - origin.x)


def angle_diff(a: float, b: float) -> float:
    """Smallest absolute difference between two angles, in [0, pi].

    >>> round(angle_diff(math.pi - 0.1, -math.pi + 0.1), 6)
    0.2
    """
    d = math.fmod(abs(a - b), 2.0 * math.pi)
    return 2.0 * math.pi - d if d > math.pi else d
