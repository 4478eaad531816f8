"""World objects: the elements of a robot's world model (section 4.1).

A :class:`WorldObject` is an immutable value: an id, a type name, a location
in GS, attributes, the time it was sensed or told, and its source (the
sensor that sensed it, or the robot that told it). The World Modeler replaces
an object by a new value; it never mutates one in place, so a reader holding
an object is never surprised.

>>> from mapfocus.model.space import Point
>>> puck = WorldObject("item-1", "item", Point(2.0, 3.0), timestamp=1.5, source="sensor:camera")
>>> moved = puck.moved_to(Point(2.5, 3.0), timestamp=2.0)
>>> puck.location, moved.location
(Point(2, 3, 0), Point(2.5, 3, 0))
>>> puck.attributes["colour"] = "red"
Traceback (most recent call last):
...
TypeError: 'mappingproxy' object does not support item assignment
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from mapfocus.model.space import EVERYWHERE, Location, Point

__all__ = ["WorldObject"]

_EMPTY: Mapping[str, Any] = MappingProxyType({})


def _freeze(attrs: Mapping[str, Any] | None) -> Mapping[str, Any]:
    if not attrs:
        return _EMPTY
    if isinstance(attrs, MappingProxyType):
        return attrs
    return MappingProxyType(dict(attrs))


@dataclass(frozen=True, slots=True, eq=True)
class WorldObject:
    """One object of the world model; immutable.

    ``source`` follows the convention ``"sensor:<name>"`` for what the robot
    sensed itself and ``"robot:<id>"`` for what another robot told it.
    """

    id: str
    type: str
    location: Location = EVERYWHERE
    attributes: Mapping[str, Any] = field(default_factory=lambda: _EMPTY)
    timestamp: float = 0.0
    source: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "attributes", _freeze(self.attributes))
        if not isinstance(self.location, Point) and self.location is not EVERYWHERE:
            object.__setattr__(self, "location", Point(*self.location))  # type: ignore[misc]

    def replace(self, **changes: Any) -> WorldObject:
        """A copy with ``changes`` applied (the original is untouched)."""
        return dataclasses.replace(self, **changes)

    def moved_to(self, location: Location, *, timestamp: float | None = None) -> WorldObject:
        """A copy at ``location`` (and ``timestamp`` if given)."""
        ts = self.timestamp if timestamp is None else timestamp
        return dataclasses.replace(self, location=location, timestamp=ts)

    def with_attributes(self, **attributes: Any) -> WorldObject:
        """A copy whose attributes are updated by ``attributes``."""
        merged = dict(self.attributes)
        merged.update(attributes)
        return dataclasses.replace(self, attributes=merged)
