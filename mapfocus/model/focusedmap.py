"""The focused map: the subset of the world model that is local to the robot.

Only the Map Focuser writes a :class:`FocusedMap`; the Selector and anything
else read it. Every write is an :class:`FocusEvent` (insert, update or
delete) delivered to the subscribed listeners, in order, and recorded in a
change log so that a reader that polls can ask what changed since a version,
exactly as with the world model. Snapshots are copy-on-write.

>>> from mapfocus.model.space import Point
>>> from mapfocus.model.worldobject import WorldObject
>>> fm = FocusedMap()
>>> fm.subscribe(lambda e: print(e.kind, e.obj.id))
>>> fm._insert(WorldObject("i1", "item", Point(0, 0)))
insert i1
>>> "i1" in fm, len(fm)
(True, 1)
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence

from mapfocus.model.worldmodel import Change, Snapshot, VersionedStore
from mapfocus.model.worldobject import WorldObject

__all__ = ["FocusEvent", "FocusedMap", "Listener"]

#: A focused-map event is a change record: version, kind and object.
FocusEvent = Change
Listener = Callable[[FocusEvent], None]


class FocusedMap:
    """Objects local to the robot, with insert/update/delete events."""

    # Slots: every robot's behaviours read their map every tick.
    __slots__ = ("_by_type", "_listeners", "_store", "_type_versions")

    def __init__(self, *, history: int = 1 << 14) -> None:
        self._store = VersionedStore(history=history)
        self._listeners: list[Listener] = []
        # Conditions quantify over one type at a time: keep each type's objects.
        self._by_type: dict[str, dict[str, WorldObject]] = {}
        # The version of each type's last change: a reader of one type (a
        # condition over items) can tell that its input did not change while
        # other types' objects (robots moving in view) did.
        self._type_versions: dict[str, int] = {}

    # -- reading ---------------------------------------------------------------
    @property
    def version(self) -> int:
        return self._store.version

    def __len__(self) -> int:
        return len(self._store)

    def __contains__(self, object_id: object) -> bool:
        return isinstance(object_id, str) and self._store._contains(object_id)

    def get(self, object_id: str) -> WorldObject | None:
        return self._store.get(object_id)

    def snapshot(self) -> Snapshot:
        """A read-only copy of the focused map (O(1), copy-on-write)."""
        return self._store.snapshot()

    def ids(self) -> set[str]:
        return set(self._store.snapshot())

    def __iter__(self) -> Iterator[WorldObject]:
        return iter(self._store.snapshot().values())

    def of_type(self, type_name: str) -> Sequence[WorldObject]:
        """The focused objects of ``type_name``, in the order they entered."""
        bucket = self._by_type.get(type_name)
        return () if bucket is None else tuple(bucket.values())

    def type_version(self, type_name: str) -> int:
        """The map's version at the last write touching an object of ``type_name``
        (0 if none ever did): :meth:`of_type` can only differ across versions
        where this differs.

        >>> from mapfocus.model.space import Point
        >>> fm = FocusedMap()
        >>> fm._insert(WorldObject("i1", "item", Point(0, 0)))
        >>> fm._insert(WorldObject("r2", "robot", Point(1, 0)))
        >>> fm.type_version("item"), fm.type_version("robot"), fm.type_version("home")
        (1, 2, 0)
        """
        return self._type_versions.get(type_name, 0)

    def changes_since(self, version: int) -> Sequence[FocusEvent]:
        return self._store.changes_since(version)

    def subscribe(self, listener: Listener) -> None:
        """Call ``listener(event)`` after every insert, update and delete."""
        self._listeners.append(listener)

    def unsubscribe(self, listener: Listener) -> None:
        """Stop calling ``listener`` (subscribed before); a viewer that closes
        must not keep being called, nor keep the map's listeners growing."""
        self._listeners.remove(listener)

    # -- writing: the Map Focuser only ----------------------------------------------
    def _emit(self) -> None:
        if self._listeners:
            event = self._store._log[-1]
            for listener in self._listeners:
                listener(event)

    def _insert(self, obj: WorldObject) -> None:
        with self._store.lock:
            self._store._insert(obj)
            self._by_type.setdefault(obj.type, {})[obj.id] = obj
            self._type_versions[obj.type] = self._store.version
            self._emit()

    def _update(self, obj: WorldObject) -> None:
        with self._store.lock:
            old = self._store.get(obj.id)
            self._store._update(obj)
            if old is not None and old.type != obj.type:
                del self._by_type[old.type][obj.id]
                self._type_versions[old.type] = self._store.version
            self._by_type.setdefault(obj.type, {})[obj.id] = obj
            self._type_versions[obj.type] = self._store.version
            self._emit()

    def _delete(self, object_id: str) -> None:
        with self._store.lock:
            old = self._store.get(object_id)
            self._store._delete(object_id)
            if old is not None:
                del self._by_type[old.type][object_id]
                self._type_versions[old.type] = self._store.version
            self._emit()
