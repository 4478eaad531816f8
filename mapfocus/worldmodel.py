"""The world model: an unordered set of world objects, and read-only views of it.

Only the :class:`~mapfocus.modeler.WorldModeler` writes a :class:`WorldModel`
(section 3.1). Every other module holds a :class:`WorldModelView`, which can

* take a :class:`Snapshot` -- the paper's SerialCopy: a read-only, serial
  (ordered) copy that the writer cannot change under the reader;
* ask which :class:`Change` s happened since a version (the change log), so a
  reader such as the incremental Map Focuser does work proportional to what
  changed, not to the size of the model.

A snapshot costs O(1): the model's storage is copy-on-write, so the writer
copies it at its next write only while a snapshot of the current version is
alive (once per snapshot, however many writes follow). Modifying a snapshot
or a view raises :class:`~mapfocus.errors.ReadOnlyError`.

>>> from mapfocus.modeler import WorldModeler, Insert
>>> from mapfocus.gs import Point
>>> from mapfocus.worldobject import WorldObject
>>> wm = WorldModeler()
>>> v0 = wm.view.version
>>> _ = wm.apply([Insert(WorldObject("i1", "item", Point(1, 1)))])
>>> snap = wm.view.snapshot()
>>> _ = wm.apply([Insert(WorldObject("i2", "item", Point(2, 2)))])
>>> len(snap), len(wm.view)                 # the snapshot did not change
(1, 2)
>>> [c.kind + ":" + c.obj.id for c in wm.view.changes_since(v0)]
['insert:i1', 'insert:i2']
>>> snap["i3"] = None
Traceback (most recent call last):
...
mapfocus.errors.ReadOnlyError: a world-model snapshot is read-only: only the World Modeler writes
"""

from __future__ import annotations

import threading
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal, NoReturn

from mapfocus.errors import (
    DuplicateObjectError,
    HistoryTruncatedError,
    ObjectNotFoundError,
    ReadOnlyError,
)
from mapfocus.worldobject import WorldObject

ChangeKind = Literal["insert", "update", "delete"]

#: How many changes the log keeps before readers that lag further resync.
DEFAULT_HISTORY = 1 << 16


@dataclass(frozen=True, slots=True)
class Change:
    """One write: ``obj`` is the new value (for a delete, the removed one)."""

    version: int
    kind: ChangeKind
    obj: WorldObject


def _read_only(*_: object, **__: object) -> NoReturn:
    raise ReadOnlyError("a world-model snapshot is read-only: only the World Modeler writes")


class Snapshot(Mapping[str, WorldObject]):
    """A read-only serial copy of the world model at one version.

    Iterating gives ids in a deterministic order (the order of insertion,
    which is deterministic for deterministic inputs); :meth:`serial` gives
    the objects as a tuple, the ``MapCopy`` of Algorithm 1.
    """

    __slots__ = ("_objects", "version")

    def __init__(self, objects: Mapping[str, WorldObject], version: int) -> None:
        self._objects: Mapping[str, WorldObject] = MappingProxyType(
            objects if isinstance(objects, dict) else dict(objects)
        )
        self.version = version

    def __getitem__(self, key: str) -> WorldObject:
        return self._objects[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._objects)

    def __len__(self) -> int:
        return len(self._objects)

    def serial(self) -> tuple[WorldObject, ...]:
        """The objects as a sequence that can be scanned by index."""
        return tuple(self._objects.values())

    __setitem__ = __delitem__ = insert = update = delete = clear = pop = _read_only

    def __setattr__(self, name: str, value: object) -> None:
        if hasattr(self, "version"):
            _read_only()
        object.__setattr__(self, name, value)


class WorldModel:
    """Storage of the world model; written only through a WorldModeler.

    Thread-safe: writes and snapshots are serialised by one lock.
    """

    def __init__(self, *, history: int = DEFAULT_HISTORY) -> None:
        self._objects: dict[str, WorldObject] = {}
        self._shared = False  # a live snapshot references self._objects
        self._version = 0
        self._history = history
        self._log: list[Change] = []
        self._log_base = 0  # version of the change just before self._log[0]
        self.lock = threading.RLock()

    # -- read side -------------------------------------------------------
    @property
    def version(self) -> int:
        return self._version

    def __len__(self) -> int:
        return len(self._objects)

    def get(self, object_id: str) -> WorldObject | None:
        return self._objects.get(object_id)

    def snapshot(self) -> Snapshot:
        with self.lock:
            self._shared = True
            return Snapshot(self._objects, self._version)

    def changes_since(self, version: int) -> Sequence[Change]:
        with self.lock:
            if version < self._log_base:
                raise HistoryTruncatedError(
                    f"changes since version {version} are gone (log starts after "
                    f"{self._log_base}); take a snapshot instead"
                )
            return tuple(self._log[version - self._log_base :])

    # -- write side (WorldModeler only) -----------------------------------
    def _writable(self) -> dict[str, WorldObject]:
        if self._shared:
            self._objects = dict(self._objects)
            self._shared = False
        return self._objects

    def _record(self, kind: ChangeKind, obj: WorldObject) -> None:
        self._version += 1
        self._log.append(Change(self._version, kind, obj))
        if len(self._log) > 2 * self._history:
            drop = len(self._log) - self._history
            del self._log[:drop]
            self._log_base += drop

    def _insert(self, obj: WorldObject) -> None:
        objects = self._writable()
        if obj.id in objects:
            raise DuplicateObjectError(f"object '{obj.id}' is already in the world model")
        objects[obj.id] = obj
        self._record("insert", obj)

    def _update(self, obj: WorldObject) -> None:
        objects = self._writable()
        if obj.id not in objects:
            raise ObjectNotFoundError(obj.id)
        objects[obj.id] = obj
        self._record("update", obj)

    def _delete(self, object_id: str) -> None:
        objects = self._writable()
        old = objects.pop(object_id, None)
        if old is None:
            raise ObjectNotFoundError(object_id)
        self._record("delete", old)

    def _contains(self, object_id: str) -> bool:
        return object_id in self._objects


class WorldModelView:
    """The read-only face of a world model, given to every module but the writer."""

    __slots__ = ("_model",)
    _model: WorldModel

    def __init__(self, model: WorldModel) -> None:
        object.__setattr__(self, "_model", model)

    @property
    def version(self) -> int:
        """Number of writes so far; strictly increases with every change."""
        return self._model.version

    def snapshot(self) -> Snapshot:
        """The SerialCopy of the current model (O(1), copy-on-write)."""
        return self._model.snapshot()

    def changes_since(self, version: int) -> Sequence[Change]:
        """Changes with ``change.version > version``, oldest first.

        Raises :class:`~mapfocus.errors.HistoryTruncatedError` when the log no
        longer reaches back that far.
        """
        return self._model.changes_since(version)

    def get(self, object_id: str) -> WorldObject | None:
        return self._model.get(object_id)

    def __len__(self) -> int:
        return len(self._model)

    def __contains__(self, object_id: object) -> bool:
        return isinstance(object_id, str) and self._model.get(object_id) is not None

    def __setattr__(self, name: str, value: object) -> None:
        _read_only()

    __setitem__ = __delitem__ = insert = update = delete = _read_only
