"""The focused map: the subset of the world model that is local to the robot.

Only the Map Focuser writes a :class:`FocusedMap`; the Selector and anything
else read it. Every write is an :class:`FocusEvent` (insert, update or
delete) delivered to the subscribed listeners, in order, and recorded in a
change log so that a reader that polls can ask what changed since a version,
exactly as with the world model. Snapshots are O(1).

**One pass at a time.** The focuser writes a whole pass at once
(:meth:`FocusedMap._apply`), and readers in other threads (a Selector, a
viewer) only ever see the result of whole passes, never a map that mixes
two: the pass is applied to the writer's own copy, and its result is then
*published* by swapping one reference to an immutable record (the objects,
each type's objects in entry order, the versions). Every read
(:meth:`snapshot`, :meth:`of_type`, iteration, ``len``, :meth:`get`,
:attr:`version`) takes that reference once, so it needs no lock and cannot be
torn; two separate reads may of course see two different passes.

**Listeners run after the pass is published**, outside every lock, with the
pass's events in order; a listener therefore sees the map as the whole pass
left it. A listener that raises cannot damage the map or the focuser (the
map was updated first): its error is logged on the ``mapfocus.model.focusedmap``
logger, kept in :attr:`FocusedMap.listener_failures`, and the remaining
listeners and events are still delivered.

>>> from mapfocus.model.space import Point
>>> from mapfocus.model.worldobject import WorldObject
>>> fm = FocusedMap()
>>> fm.subscribe(lambda e: print(e.kind, e.obj.id))
>>> fm._insert(WorldObject("i1", "item", Point(0, 0)))
insert i1
>>> "i1" in fm, len(fm)
(True, 1)
>>> fm._apply(["i1"], [], [WorldObject("i2", "item", Point(1, 0))])   # one pass, two events
delete i1
insert i2
>>> [o.id for o in fm.of_type("item")], fm.version
(['i2'], 3)
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass

from mapfocus.model.worldmodel import Change, Snapshot, VersionedStore
from mapfocus.model.worldobject import WorldObject

__all__ = ["FocusEvent", "FocusedMap", "Listener", "ListenerFailure"]

#: A focused-map event is a change record: version, kind and object.
FocusEvent = Change
Listener = Callable[[FocusEvent], None]

_log = logging.getLogger(__name__)

#: How many listener failures a map keeps (the oldest are dropped; all are logged).
_KEPT_FAILURES = 100


@dataclass(frozen=True)
class ListenerFailure:
    """A listener that raised while an event was delivered to it."""

    listener: Listener
    event: FocusEvent
    error: Exception


class _Published:
    """One pass's result, never changed once published: readers take it whole.

    ``types`` maps a type to (the map's version at that type's last change,
    its objects in the order they entered).
    """

    __slots__ = ("objects", "types", "version")

    def __init__(self, objects: dict[str, WorldObject],
                 types: dict[str, tuple[int, tuple[WorldObject, ...]]], version: int) -> None:
        self.objects = objects
        self.types = types
        self.version = version


_EMPTY = _Published({}, {}, 0)


class FocusedMap:
    """Objects local to the robot, with insert/update/delete events."""

    # Slots: every robot's behaviours read their map every tick.
    __slots__ = ("_buckets", "_failures", "_listeners", "_pub", "_store", "_type_versions",
                 "written_out_of_band")

    def __init__(self, *, history: int = 1 << 14) -> None:
        # The writer's side: the store (objects, version, change log, lock) and,
        # per type, its objects in entry order with the version of its last change.
        self._store = VersionedStore(history=history)
        self._buckets: dict[str, dict[str, WorldObject]] = {}
        self._type_versions: dict[str, int] = {}
        self._listeners: list[Listener] = []
        self._failures: deque[ListenerFailure] = deque(maxlen=_KEPT_FAILURES)
        # The readers' side: the last pass's result, swapped whole.
        self._pub = _EMPTY
        #: Set by the one-event writes (``_insert``, ``_update``, ``_delete``),
        #: which are not the focuser's: its next full pass then repairs the map.
        self.written_out_of_band = False

    # -- reading: each read takes the published pass once ---------------------------
    @property
    def version(self) -> int:
        return self._pub.version

    def __len__(self) -> int:
        return len(self._pub.objects)

    def __contains__(self, object_id: object) -> bool:
        return isinstance(object_id, str) and object_id in self._pub.objects

    def get(self, object_id: str) -> WorldObject | None:
        return self._pub.objects.get(object_id)

    def snapshot(self) -> Snapshot:
        """A read-only copy of the focused map (O(1): a published pass never changes)."""
        pub = self._pub
        return Snapshot(pub.objects, pub.version)

    def ids(self) -> set[str]:
        return set(self._pub.objects)

    def __iter__(self) -> Iterator[WorldObject]:
        return iter(self._pub.objects.values())

    def of_type(self, type_name: str) -> Sequence[WorldObject]:
        """The focused objects of ``type_name``, in the order they entered."""
        entry = self._pub.types.get(type_name)
        return () if entry is None else entry[1]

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
        entry = self._pub.types.get(type_name)
        return 0 if entry is None else entry[0]

    def changes_since(self, version: int) -> Sequence[FocusEvent]:
        """Changes after ``version``, oldest first, up to the last published pass."""
        return self._store.changes_since(version)

    def subscribe(self, listener: Listener) -> None:
        """Call ``listener(event)`` for every insert, update and delete, after the
        pass that made it is published (see the module docstring)."""
        self._listeners.append(listener)

    def unsubscribe(self, listener: Listener) -> None:
        """Stop calling ``listener`` (subscribed before); a viewer that closes
        must not keep being called, nor keep the map's listeners growing."""
        self._listeners.remove(listener)

    @property
    def listener_failures(self) -> tuple[ListenerFailure, ...]:
        """The last listener failures (up to 100), oldest first; each was logged."""
        return tuple(self._failures)

    # -- writing: the Map Focuser only ----------------------------------------------
    def _apply(self, deletes: Sequence[str], updates: Sequence[WorldObject],
               inserts: Sequence[WorldObject]) -> None:
        """Apply one pass (deletes, then updates, then inserts), publish its result
        at once, then deliver its events.

        The pass says what the map must hold afterwards, so it is applied as
        such even to a map that was written behind the focuser's back: the
        delete of an absent id is skipped, the update of an absent object
        inserts it and the insert of a present one updates it. Nothing can
        fail halfway, so there is never half a pass to publish.
        """
        if not (deletes or updates or inserts):
            return
        store = self._store
        events: list[FocusEvent] | None = [] if self._listeners else None
        with store.lock:  # one writer; changes_since waits for the whole pass
            # Written in place: the store copies the dict the last pass published
            # (once, here), and nobody else can see this copy until it is published.
            objects = store._writable()
            record, log = store._record, store._log
            buckets, versions = self._buckets, self._type_versions
            touched: dict[str, None] = {}
            for oid in deletes:
                old = objects.pop(oid, None)
                if old is None:
                    continue
                record("delete", old)
                del buckets[old.type][oid]
                versions[old.type] = store._version
                touched[old.type] = None
                if events is not None:
                    events.append(log[-1])
            for objs in (updates, inserts):
                for obj in objs:
                    oid, type_name = obj.id, obj.type
                    old = objects.get(oid)
                    objects[oid] = obj
                    if old is None:
                        record("insert", obj)
                    else:
                        record("update", obj)
                        if old.type != type_name:  # an id that changes type changes bucket
                            del buckets[old.type][oid]
                            versions[old.type] = store._version
                            touched[old.type] = None
                    bucket = buckets.get(type_name)
                    if bucket is None:
                        bucket = buckets[type_name] = {}
                    bucket[oid] = obj
                    versions[type_name] = store._version
                    touched[type_name] = None
                    if events is not None:
                        events.append(log[-1])
            self._publish(touched)
        if events:
            self._deliver(events)

    def _publish(self, touched: Iterable[str]) -> None:
        """Swap in the new result (under the store's lock, after the pass's writes)."""
        store = self._store
        types = dict(self._pub.types)
        versions, buckets = self._type_versions, self._buckets
        for type_name in touched:
            types[type_name] = (versions[type_name], tuple(buckets[type_name].values()))
        # The published dict must never change: the store copies it at its next write.
        store._shared = True
        self._pub = _Published(store._objects, types, store._version)

    def _deliver(self, events: Sequence[FocusEvent]) -> None:
        listeners = tuple(self._listeners)  # one may unsubscribe while being called
        for event in events:
            for listener in listeners:
                try:
                    listener(event)
                except Exception as exc:  # isolated: the map is already right
                    self._failed(listener, event, exc)

    def _failed(self, listener: Listener, event: FocusEvent, exc: Exception) -> None:
        self._failures.append(ListenerFailure(listener, event, exc))
        _log.error("focused-map listener %r raised %s on %s %s (the map is unaffected)",
                   listener, type(exc).__name__, event.kind, event.obj.id, exc_info=exc)

    # One-event passes, for tests and tools that write a map directly. Unlike a
    # pass they refuse what a pass would repair, as the world model does.
    def _insert(self, obj: WorldObject) -> None:
        if obj.id in self._pub.objects:
            self._store._insert(obj)  # raises DuplicateObjectError
        self.written_out_of_band = True
        self._apply((), (), (obj,))

    def _update(self, obj: WorldObject) -> None:
        if obj.id not in self._pub.objects:
            self._store._update(obj)  # raises ObjectNotFoundError
        self.written_out_of_band = True
        self._apply((), (obj,), ())

    def _delete(self, object_id: str) -> None:
        if object_id not in self._pub.objects:
            self._store._delete(object_id)  # raises ObjectNotFoundError
        self.written_out_of_band = True
        self._apply((object_id,), (), ())
