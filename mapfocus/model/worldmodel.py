"""The world model: an unordered set of world objects, and read-only views of it.

Only the :class:`~mapfocus.model.modeler.WorldModeler` writes a :class:`WorldModel`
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

>>> from mapfocus.model.modeler import WorldModeler, Insert
>>> from mapfocus.model.space import Point
>>> from mapfocus.model.worldobject import WorldObject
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

import math
import threading
from collections.abc import Callable, Iterable, Iterator, KeysView, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from itertools import chain
from types import MappingProxyType
from typing import Any, Literal, NoReturn, TypeAlias

import numpy as np
import numpy.typing as npt

from mapfocus.errors import (
    DuplicateObjectError,
    HistoryTruncatedError,
    ObjectNotFoundError,
    ReadOnlyError,
)
from mapfocus.model.space import Everywhere, Point
from mapfocus.model.worldobject import WorldObject

__all__ = [
    "DEFAULT_HISTORY",
    "Batch",
    "BoolArray",
    "Cell",
    "Change",
    "ChangeKind",
    "ColumnarView",
    "FloatArray",
    "IntArray",
    "Snapshot",
    "TypeTable",
    "VersionedStore",
    "WorldModel",
    "WorldModelView",
]

BoolArray: TypeAlias = npt.NDArray[np.bool_]
FloatArray: TypeAlias = npt.NDArray[np.float64]
IntArray: TypeAlias = npt.NDArray[np.intp]
Cell: TypeAlias = tuple[int, int]

ChangeKind = Literal["insert", "update", "delete"]

#: How many changes the log keeps before readers that lag further resync.
DEFAULT_HISTORY = 1 << 16


@dataclass(frozen=True, slots=True)
class Change:
    """One write: ``obj`` is the new value (for a delete, the removed one)."""

    version: int
    kind: ChangeKind
    obj: WorldObject


class Batch:
    """Columns of ``n`` objects of one type, for vectorised evaluation.

    ``x, y, z`` are float64 coordinates, NaN for objects located EVERYWHERE
    (so every distance comparison with them is False, as :mod:`mapfocus.model.space`
    defines); ``timestamp`` is when each was sensed or told. ``objects`` is
    built only if a metric asks for attributes.
    """

    __slots__ = ("__dict__", "_made", "_objects", "n", "timestamp", "x", "y", "z")

    def __init__(
        self,
        x: FloatArray,
        y: FloatArray,
        z: FloatArray,
        timestamp: FloatArray,
        objects: Callable[[], Sequence[WorldObject | None]],
    ) -> None:
        self.x, self.y, self.z, self.timestamp = x, y, z, timestamp
        self._objects = objects
        self._made: Sequence[WorldObject | None] | None = None
        self.n = len(x)

    @classmethod
    def of(cls, objs: Sequence[WorldObject]) -> Batch:
        """A batch built from objects (used by tests and the reference path)."""
        n = len(objs)
        xyz = np.full((3, n), np.nan)
        for i, o in enumerate(objs):
            if not isinstance(o.location, Everywhere):
                xyz[:, i] = o.location
        ts = np.array([o.timestamp for o in objs], dtype=np.float64)
        return cls(xyz[0], xyz[1], xyz[2], ts, lambda: objs)

    @property
    def objects(self) -> Sequence[WorldObject | None]:
        """The rows' objects, made on first use and kept (a plain slot rather
        than a ``cached_property``, whose lock costs more than the list)."""
        made = self._made
        if made is None:
            made = self._made = self._objects()
        return made

    def attr(self, name: str) -> list[Any]:
        """Values of attribute ``name`` (None where unset or the row is empty)."""
        return [None if o is None else o.attributes.get(name) for o in self.objects]


def _read_only(*_: object, **__: object) -> NoReturn:
    raise ReadOnlyError("a world-model snapshot is read-only: only the World Modeler writes")


class Snapshot(Mapping[str, WorldObject]):
    """A read-only serial copy of the world model at one version.

    Iterating gives ids in a deterministic order (the order of insertion,
    which is deterministic for deterministic inputs); :meth:`serial` gives
    the objects as a tuple, the ``MapCopy`` of Algorithm 1.
    """

    __slots__ = ("_objects", "version")

    _objects: Mapping[str, WorldObject]
    version: int

    def __init__(self, objects: Mapping[str, WorldObject], version: int) -> None:
        # Set past the read-only __setattr__ (its hasattr test costs more than
        # the rest of a snapshot, which is taken at every sensor acquisition).
        object.__setattr__(self, "_objects", MappingProxyType(
            objects if isinstance(objects, dict) else dict(objects)))
        object.__setattr__(self, "version", version)

    def __getitem__(self, key: str) -> WorldObject:
        return self._objects[key]

    # Mapping's own __contains__ and get go through __getitem__ and KeyError;
    # these ask the mapping directly, with the same answers (sensors ask often).
    def __contains__(self, key: object) -> bool:
        return key in self._objects

    def get(self, key: str, default: Any = None) -> Any:
        return self._objects.get(key, default)

    def __iter__(self) -> Iterator[str]:
        return iter(self._objects)

    def __len__(self) -> int:
        return len(self._objects)

    def keys(self) -> KeysView[str]:
        """The ids, as the underlying mapping's own keys view: the same set as
        ``Mapping.keys`` gives, whose ``in`` runs in C instead of through
        :meth:`__contains__` (a range scan asks once per ray, 20 times a second).

        >>> 'a' in Snapshot({'a': WorldObject('a', 't')}, 1).keys()
        True
        """
        return self._objects.keys()

    def serial(self) -> tuple[WorldObject, ...]:
        """The objects as a sequence that can be scanned by index."""
        return tuple(self._objects.values())

    __setitem__ = __delitem__ = insert = update = delete = clear = pop = _read_only

    def __setattr__(self, name: str, value: object) -> None:
        if hasattr(self, "version"):
            _read_only()
        object.__setattr__(self, name, value)


class VersionedStore:
    """A versioned id -> object mapping: copy-on-write snapshots and a change log.

    Thread-safe: writes and snapshots are serialised by one lock. The world
    model and the focused map are both built on it.
    """

    __slots__ = ("_history", "_log", "_log_base", "_objects", "_shared", "_version", "lock")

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


class TypeTable:
    """The objects of one type as columns, for vectorised focus passes.

    Rows are stable for an object's lifetime and reused after a delete. The
    columns ``x, y, z, timestamp`` are contiguous float64 arrays (a focus
    pass streams ``x`` and ``y`` only), NaN coordinates for objects located
    EVERYWHERE and for empty rows, so every distance test on them is False.
    A uniform grid over (x, y) answers "which rows may be within r of this
    point" in time proportional to the answer.

    Owned and written by the World Modeler; readers get read-only views,
    and only while they hold the model's lock (:meth:`WorldModelView.reading`).
    """

    def __init__(self, type_name: str, cell_size: float, capacity: int = 64) -> None:
        self.type = type_name
        self.cell_size = cell_size
        self.n = 0
        self._x = np.full(capacity, np.nan)
        self._y = np.full(capacity, np.nan)
        self._z = np.full(capacity, np.nan)
        self._ts = np.full(capacity, np.nan)
        self._alive = np.zeros(capacity, dtype=np.bool_)
        self._ver = np.zeros(capacity, dtype=np.int64)  # model version of each row's write
        self._objs: list[WorldObject | None] = []
        self._free: list[int] = []
        self._cell_of: list[Cell | None] = []
        self._grid: dict[Cell, set[int]] = {}
        self._freeze_columns()

    def _freeze_columns(self) -> None:
        """Read-only views of the whole columns, made once per allocation: a
        slice of one is the read-only view a reader gets, for the cost of the
        slice (a focus pass asks for several per table)."""
        self._ro_x, self._ro_y, self._ro_z, self._ro_ts = (
            _frozen(self._x), _frozen(self._y), _frozen(self._z), _frozen(self._ts))
        self._ro_alive, self._ro_ver = _frozen(self._alive), _frozen(self._ver)

    # -- reading (under the model's lock) -----------------------------------
    def __len__(self) -> int:
        return self.n - len(self._free)

    @property
    def capacity(self) -> int:
        return len(self._alive)

    def object(self, row: int) -> WorldObject | None:
        """The object in ``row``, or None for an empty row."""
        return self._objs[row]

    def versions(self) -> npt.NDArray[np.int64]:
        """Read-only: the model version at which each row ``[0, n)`` was last written
        (a reader compares it with what it saw, without touching the objects)."""
        return self._ro_ver[: self.n]

    def alive(self) -> BoolArray:
        """Read-only mask of the rows ``[0, n)`` that hold an object."""
        return self._ro_alive[: self.n]

    def objects(self) -> list[WorldObject | None]:
        """The objects of rows ``[0, n)`` (None for an empty row), as a new list.

        Objects are immutable and every write puts a new one in its row, so a
        plain-Python reader (:class:`~mapfocus.focus.small.FastMapFocuser`)
        finds the rows written since it last looked by comparing identities,
        without numpy.
        """
        return self._objs[: self.n]

    def row_values(
        self, row: int
    ) -> tuple[WorldObject | None, float, float, float, float, Cell | None, int]:
        """Row ``row`` as a plain-Python reader needs it: its object; the
        ``x, y, z, timestamp`` the columns hold, as Python floats (exactly the
        values a vectorised metric computes with, NaN for EVERYWHERE and empty
        rows); its grid cell (None: EVERYWHERE or empty); and the model version
        of its last write (as :meth:`versions`)."""
        return (self._objs[row], float(self._x[row]), float(self._y[row]), float(self._z[row]),
                float(self._ts[row]), self._cell_of[row], int(self._ver[row]))

    def batch(self, rows: IntArray | None = None) -> Batch:
        """Columns of all rows ``[0, n)``, or of ``rows``, as a :class:`Batch`."""
        objs = self._objs
        if rows is None:
            n = self.n
            return Batch(self._ro_x[:n], self._ro_y[:n], self._ro_z[:n], self._ro_ts[:n],
                         lambda: objs[:n])
        return Batch(self._x[rows], self._y[rows], self._z[rows], self._ts[rows],
                     lambda: [objs[r] for r in rows.tolist()])

    def rows_near(self, x: float, y: float, radius: float) -> IntArray:
        """Rows in the grid cells that overlap the square of half-side ``radius``
        around (x, y): a superset of the rows within ``radius``. A radius or
        centre that is not finite bounds nothing: every row (the cell
        arithmetic below would overflow on it)."""
        if not math.isfinite(x + y + radius):
            return np.fromiter(chain.from_iterable(self._grid.values()), dtype=np.intp)
        s = self.cell_size
        x0, x1 = math.floor((x - radius) / s), math.floor((x + radius) / s)
        y0, y1 = math.floor((y - radius) / s), math.floor((y + radius) / s)
        grid = self._grid
        if (x1 - x0 + 1) * (y1 - y0 + 1) > len(grid):
            hits: Iterable[set[int]] = (
                b for (cx, cy), b in grid.items() if x0 <= cx <= x1 and y0 <= cy <= y1
            )
        else:
            hits = (
                b
                for cx in range(x0, x1 + 1)
                for cy in range(y0, y1 + 1)
                if (b := grid.get((cx, cy))) is not None
            )
        return np.fromiter(chain.from_iterable(hits), dtype=np.intp)

    # -- writing (the World Modeler only) -----------------------------------------
    def _grow(self) -> None:
        cap = 2 * self.capacity
        for name in ("_x", "_y", "_z", "_ts"):
            old = getattr(self, name)
            new = np.full(cap, np.nan)
            new[: len(old)] = old
            setattr(self, name, new)
        alive = np.zeros(cap, dtype=np.bool_)
        alive[: len(self._alive)] = self._alive
        self._alive = alive
        ver = np.zeros(cap, dtype=np.int64)
        ver[: len(self._ver)] = self._ver
        self._ver = ver
        self._freeze_columns()

    def _put(self, obj: WorldObject, row: int | None, version: int = 0) -> int:
        """Write ``obj`` into ``row`` (None: a new row) at model ``version``."""
        if row is None:
            if self._free:
                row = self._free.pop()
            else:
                row = self.n
                self.n += 1
                if row >= self.capacity:
                    self._grow()
                self._objs.append(None)
                self._cell_of.append(None)
            self._alive[row] = True
        loc = obj.location
        if loc.__class__ is Point:
            x, y, z = loc
            s = self.cell_size
            cell: Cell | None = (math.floor(x / s), math.floor(y / s))
        else:
            x = y = z = math.nan
            cell = None
        self._x[row], self._y[row], self._z[row], self._ts[row] = x, y, z, obj.timestamp
        self._objs[row] = obj
        self._ver[row] = version
        if self._cell_of[row] != cell:  # most writes stay in their cell
            self._refile(row, cell)
        return row

    def _remove(self, row: int) -> None:
        self._x[row] = self._y[row] = self._z[row] = self._ts[row] = math.nan
        self._alive[row] = False
        self._objs[row] = None
        self._refile(row, None)
        self._free.append(row)

    def _refile(self, row: int, cell: Cell | None) -> None:
        old = self._cell_of[row]
        if old == cell:
            return
        if old is not None:
            bucket = self._grid[old]
            bucket.discard(row)
            if not bucket:
                del self._grid[old]
        if cell is not None:
            target = self._grid.get(cell)
            if target is None:
                self._grid[cell] = {row}
            else:
                target.add(row)
        self._cell_of[row] = cell


def _frozen(a: npt.NDArray[Any]) -> npt.NDArray[Any]:
    view = a.view()
    view.flags.writeable = False
    return view


class WorldModel(VersionedStore):
    """The world model: the versioned store plus a :class:`TypeTable` per type.

    Written only through a :class:`~mapfocus.model.modeler.WorldModeler`.
    ``cell_size`` is the side (m) of the grid cells of the spatial index.
    """

    def __init__(self, *, history: int = DEFAULT_HISTORY, cell_size: float = 1.0) -> None:
        super().__init__(history=history)
        self.cell_size = cell_size
        self._tables: dict[str, TypeTable] = {}
        self._rows: dict[str, tuple[TypeTable, int]] = {}

    def tables(self) -> tuple[TypeTable, ...]:
        """The tables, in the order their types first appeared."""
        return tuple(self._tables.values())

    def _table(self, type_name: str) -> TypeTable:
        table = self._tables.get(type_name)
        if table is None:
            table = self._tables[type_name] = TypeTable(type_name, self.cell_size)
        return table

    def _insert(self, obj: WorldObject) -> None:
        super()._insert(obj)
        table = self._table(obj.type)
        self._rows[obj.id] = (table, table._put(obj, None, self._version))

    def _update(self, obj: WorldObject) -> None:
        super()._update(obj)
        table, row = self._rows[obj.id]
        if table.type == obj.type:
            table._put(obj, row, self._version)
            return
        table._remove(row)  # an id that changes type moves to the other table
        new = self._table(obj.type)
        self._rows[obj.id] = (new, new._put(obj, None, self._version))

    def _delete(self, object_id: str) -> None:
        super()._delete(object_id)
        table, row = self._rows.pop(object_id)
        table._remove(row)

    def _upsert(self, obj: WorldObject) -> None:
        """:meth:`_update` if ``obj``'s id is there, else :meth:`_insert`; the
        update of an object that keeps its type (what a sensor writes at every
        reading) done here in one call, with the same writes in the same order."""
        oid = obj.id
        if oid not in self._objects:
            self._insert(obj)
            return
        table, row = self._rows[oid]
        if table.type != obj.type:
            self._update(obj)
            return
        self._writable()[oid] = obj
        self._record("update", obj)
        table._put(obj, row, self._version)


class ColumnarView:
    """The world model's tables, for a reader holding the model's lock."""

    __slots__ = ("_model",)

    def __init__(self, model: WorldModel) -> None:
        self._model = model

    @property
    def version(self) -> int:
        return self._model.version

    def tables(self) -> tuple[TypeTable, ...]:
        return self._model.tables()

    def get(self, object_id: str) -> WorldObject | None:
        return self._model.get(object_id)

    def __enter__(self) -> ColumnarView:
        # ``with columns:`` holds the model still as WorldModelView.reading()
        # does, without a generator per pass (a reader that keeps one
        # ColumnarView: the fast focuser, many passes a second).
        self._model.lock.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self._model.lock.release()


class WorldModelView:
    """The read-only face of a world model, given to every module but the writer."""

    __slots__ = ("_model",)
    _model: WorldModel

    def __init__(self, model: WorldModel) -> None:
        object.__setattr__(self, "_model", model)

    @property
    def version(self) -> int:
        """Number of writes so far; strictly increases with every change."""
        return self._model._version  # the store's own field: read at every acquisition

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

    @contextmanager
    def reading(self) -> Iterator[ColumnarView]:
        """Hold the model still and read its columns (the focuser's SerialCopy).

        While the block runs the World Modeler waits, so the columns are one
        consistent version; keep the block short and emit nothing from it.
        """
        with self._model.lock:
            yield ColumnarView(self._model)

    def columns(self) -> ColumnarView:
        """A :class:`ColumnarView` to keep: read it only inside ``with columns:``,
        which holds the model still exactly as :meth:`reading` does."""
        return ColumnarView(self._model)

    def __len__(self) -> int:
        return len(self._model)

    def __contains__(self, object_id: object) -> bool:
        return isinstance(object_id, str) and self._model.get(object_id) is not None

    def __setattr__(self, name: str, value: object) -> None:
        _read_only()

    __setitem__ = __delitem__ = insert = update = delete = _read_only
