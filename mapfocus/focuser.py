"""The Map Focuser: Algorithm 1 of the paper, as an active entity.

The focuser only reads the world model. It keeps its own *serial copy* of
it -- a columnar mirror (coordinates and timestamps in numpy arrays, one
table per object type) brought up to date from the world model's change log
-- and filters it into a :class:`~mapfocus.focusedmap.FocusedMap`, calling
Insert, Update and Delete on it exactly as Algorithm 1 does. After any pass
the focused map is exactly ``{o in world model : IsLocal(o, state)}``.

Two ways to run a pass, with the same result:

* :meth:`MapFocuser.full_pass` evaluates every object of every type: the
  metric's vectorised mask over the whole mirror (Algorithm 1's loop, in
  numpy);
* :meth:`MapFocuser.refocus` (what :meth:`~MapFocuser.step` runs) is
  incremental: it applies the changes since the last pass, and for a type
  whose metric has a distance :meth:`~mapfocus.metrics.Metric.bound` it
  evaluates only the objects in the grid cells around the robot, since no
  object farther away can be local. Types without a bound (everywhere,
  intentions, TTL alone, ``not``) are evaluated in full every pass, so
  time-, heading- and state-dependent locality is always current.

Update events are emitted for objects that stay local and whose value
changed since the last pass (Algorithm 1 calls Update on every local object;
updating an unchanged one is a no-op, so no event is sent for it).

:func:`algorithm1` is the reference semantics in plain Python, used by the
tests as an oracle and by ``mapfocus bench focus`` as the baseline.

>>> from mapfocus.gs import Point, EVERYWHERE
>>> from mapfocus.metrics import Radius, Everywhere_
>>> from mapfocus.focus import FocusConfig
>>> from mapfocus.modeler import WorldModeler, Insert
>>> from mapfocus.robotstate import RobotState
>>> from mapfocus.worldobject import WorldObject
>>> wm = WorldModeler()
>>> _ = wm.apply([Insert(WorldObject("near", "item", Point(1, 0))),
...               Insert(WorldObject("far", "item", Point(5, 0))),
...               Insert(WorldObject("help", "communication", EVERYWHERE))])
>>> cfg = FocusConfig({"item": Radius(1.5), "communication": Everywhere_()})
>>> focuser = MapFocuser(wm.view, cfg, RobotState("r1", Point(0, 0)))
>>> stats = focuser.refocus()
>>> sorted(focuser.focused_map.ids())
['help', 'near']
>>> stats = focuser.refocus(RobotState("r1", Point(4.5, 0)))   # the robot moved
>>> sorted(focuser.focused_map.ids())
['far', 'help']
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from itertools import chain

import numpy as np
import numpy.typing as npt

from mapfocus.errors import HistoryTruncatedError
from mapfocus.focus import FocusConfig
from mapfocus.focusedmap import FocusedMap
from mapfocus.gs import Point
from mapfocus.metrics import Batch, BoolArray, FloatArray, FocusContext, Metric
from mapfocus.robotstate import RobotState
from mapfocus.worldmodel import Change, Snapshot, WorldModelView
from mapfocus.worldobject import WorldObject

IntArray = npt.NDArray[np.intp]
StateSource = RobotState | Callable[[], RobotState]
_NAN = math.nan
_DEAD = (_NAN, _NAN, _NAN, _NAN)
Cell = tuple[int, int]


@dataclass(frozen=True)
class FocusStats:
    """What one pass did: how many objects it evaluated and the events it sent."""

    version: int
    evaluated: int
    inserted: int
    updated: int
    deleted: int
    full: bool


class _Grid:
    """Uniform grid over (x, y): cell -> rows, for the objects near the robot."""

    __slots__ = ("cells", "size")

    def __init__(self, size: float) -> None:
        self.size = size
        self.cells: dict[Cell, set[int]] = {}

    def move(self, rows: IntArray, old: FloatArray, new: FloatArray) -> None:
        """Re-file ``rows`` from the cells of their ``old`` (x, y) to those of ``new``.

        NaN positions (EVERYWHERE, or no object yet) are in no cell.
        """
        oc, nc = np.floor(old / self.size), np.floor(new / self.size)
        moved = np.flatnonzero((oc != nc).any(axis=1))  # NaN != NaN: checked below
        if not len(moved):
            return
        cells = self.cells
        for row, (a, b), (c, d) in zip(rows[moved].tolist(), oc[moved].tolist(),
                                       nc[moved].tolist(), strict=True):
            if a == a:
                old_cell = (int(a), int(b))
                bucket = cells[old_cell]
                bucket.discard(row)
                if not bucket:
                    del cells[old_cell]
            if c == c:
                new_cell = (int(c), int(d))
                target = cells.get(new_cell)
                if target is None:
                    cells[new_cell] = {row}
                else:
                    target.add(row)

    def query(self, x: float, y: float, radius: float) -> IntArray:
        """Rows in the cells overlapping the square of half-side ``radius``."""
        s = self.size
        x0, x1 = math.floor((x - radius) / s), math.floor((x + radius) / s)
        y0, y1 = math.floor((y - radius) / s), math.floor((y + radius) / s)
        cells = self.cells
        if (x1 - x0 + 1) * (y1 - y0 + 1) > len(cells):
            hits: Iterable[set[int]] = (
                b for (cx, cy), b in cells.items() if x0 <= cx <= x1 and y0 <= cy <= y1
            )
        else:
            hits = (
                b
                for cx in range(x0, x1 + 1)
                for cy in range(y0, y1 + 1)
                if (b := cells.get((cx, cy))) is not None
            )
        return np.fromiter(chain.from_iterable(hits), dtype=np.intp)


class _Table:
    """The mirror of one object type: columns by row, plus focus bookkeeping.

    Coordinates are kept as rows of ``xy`` and ``zt`` (z, timestamp), so that
    writing one object touches two cache lines, not four. Writes are staged
    per row and flushed to the columns once per pass; rows freed by a delete
    are reused only after the flush.
    """

    def __init__(self, type_name: str, capacity: int = 64) -> None:
        self.type = type_name
        self.n = 0
        self.xy = np.full((capacity, 2), _NAN)
        self.zt = np.full((capacity, 2), _NAN)
        self.alive = np.zeros(capacity, dtype=np.bool_)
        self.focus = np.zeros(capacity, dtype=np.bool_)
        self.objs: list[WorldObject | None] = []
        self.free: list[int] = []
        self.born: list[int] = []
        self.freed: list[int] = []
        self.pending: dict[int, WorldObject | None] = {}
        self.focus_rows: set[int] = set()
        self.changed: set[int] = set()
        self.grid: _Grid | None = None

    def _grow(self) -> None:
        cap = 2 * len(self.alive)
        for name in ("xy", "zt"):
            old_xy = getattr(self, name)
            new_xy = np.full((cap, 2), _NAN)
            new_xy[: len(old_xy)] = old_xy
            setattr(self, name, new_xy)
        for name in ("alive", "focus"):
            old_b = getattr(self, name)
            new_b = np.zeros(cap, dtype=np.bool_)
            new_b[: len(old_b)] = old_b
            setattr(self, name, new_b)

    def insert(self, obj: WorldObject) -> int:
        if self.free:
            row = self.free.pop()
            self.objs[row] = obj
        else:
            row = self.n
            self.n += 1
            if row >= len(self.alive):
                self._grow()
            self.objs.append(obj)
        self.pending[row] = obj
        self.born.append(row)
        return row

    def delete(self, row: int) -> bool:
        """Empty ``row``; returns whether its object was in the focused map."""
        self.objs[row] = None
        self.pending[row] = None
        self.freed.append(row)
        self.changed.discard(row)
        was_focused = bool(self.focus[row])
        if was_focused:
            self.focus[row] = False
            self.focus_rows.discard(row)
        return was_focused

    def flush(self) -> None:
        """Write the staged rows to the columns (and the grid)."""
        pending = self.pending
        if not pending:
            return
        rows = np.fromiter(pending, dtype=np.intp, count=len(pending))
        # NaN coordinates for EVERYWHERE and for deleted rows.
        flat: list[float] = []
        extend, append = flat.extend, flat.append
        for o in pending.values():
            if o is None:
                extend(_DEAD)
                continue
            loc = o.location
            if loc.__class__ is Point:
                extend(loc)
                append(o.timestamp)
            else:
                extend((_NAN, _NAN, _NAN, o.timestamp))
        cols = np.array(flat).reshape(-1, 4)
        if self.grid is not None:
            self.grid.move(rows, self.xy[rows], cols[:, :2])
        self.xy[rows] = cols[:, :2]
        self.zt[rows] = cols[:, 2:]
        pending.clear()
        if self.born:
            self.alive[self.born] = True
            self.born.clear()
        if self.freed:
            self.alive[self.freed] = False
            self.free.extend(self.freed)
            self.freed.clear()

    def rebuild_grid(self, bound: float | None) -> None:
        if bound is None or not math.isfinite(bound):
            self.grid = None
            return
        grid = _Grid(max(bound, 1e-6))
        rows = np.flatnonzero(self.alive[: self.n])
        grid.move(rows, np.full((len(rows), 2), _NAN), self.xy[rows])
        self.grid = grid

    def batch(self, rows: IntArray | None = None) -> Batch:
        if rows is None:
            n, objs = self.n, self.objs
            xy, zt = self.xy[:n], self.zt[:n]
            return Batch(xy[:, 0], xy[:, 1], zt[:, 0], zt[:, 1], lambda: objs[:n])
        xy, zt = self.xy[rows], self.zt[rows]
        return Batch(xy[:, 0], xy[:, 1], zt[:, 0], zt[:, 1],
                     lambda: [self.objs[r] for r in rows.tolist()])


class MapFocuser(FocusContext):
    """Filters a world model into a focused map (section 4.2, Algorithm 1).

    ``state`` is the robot's current state, or a callable returning it (the
    robot controller owns the state; the focuser only reads it). As a
    periodic entity of a runtime it refocuses every ``period`` seconds, with
    the runtime's clock as the state's time.
    """

    def __init__(
        self,
        world: WorldModelView,
        focus: FocusConfig,
        state: StateSource,
        *,
        focused_map: FocusedMap | None = None,
        period: float = 0.05,
        name: str = "map-focuser",
        incremental: bool = True,
    ) -> None:
        self.world = world
        self.name = name
        self.period = period
        self.incremental = incremental
        self._state = state
        self._focus = focus
        self._fm = FocusedMap() if focused_map is None else focused_map
        self._tables: dict[str, _Table] = {}
        self._where: dict[str, tuple[_Table, int]] = {}
        self._version = 0
        self._counts = [0, 0, 0]  # inserted, updated, deleted during a pass

    # -- public ------------------------------------------------------------------
    @property
    def focused_map(self) -> FocusedMap:
        return self._fm

    @property
    def focus(self) -> FocusConfig:
        return self._focus

    @focus.setter
    def focus(self, config: FocusConfig) -> None:
        """Switch metrics, strength or on/off; the next pass applies it."""
        self._focus = config
        for table in self._tables.values():
            table.rebuild_grid(self._metric(table).bound())

    def current_state(self) -> RobotState:
        return self._state() if callable(self._state) else self._state

    def lookup(self, object_id: str) -> WorldObject | None:
        hit = self._where.get(object_id)
        return None if hit is None else hit[0].objs[hit[1]]

    def step(self, t: float) -> None:
        """One period of the active entity: refocus with the runtime's time."""
        state = self.current_state()
        if state.time != t:
            state = state.advanced(t)
        self.refocus(state)

    def refocus(self, state: RobotState | None = None) -> FocusStats:
        """Bring the focused map up to date: incremental unless disabled."""
        return self._pass(state, full=not self.incremental)

    def full_pass(self, state: RobotState | None = None) -> FocusStats:
        """Algorithm 1 over every object of the serial copy."""
        return self._pass(state, full=True)

    # -- the pass --------------------------------------------------------------------
    def _metric(self, table: _Table) -> Metric:
        return self._focus.metric_for(table.type)

    def _pass(self, state: RobotState | None, *, full: bool) -> FocusStats:
        if state is None:
            state = self.current_state()
        elif not callable(self._state):
            self._state = state
        self._counts = [0, 0, 0]
        self._sync()
        evaluated = 0
        for table in self._tables.values():
            evaluated += self._focus_table(table, state, full)
        ins, upd, dele = self._counts
        return FocusStats(self._version, evaluated, ins, upd, dele, full)

    def _focus_table(self, table: _Table, state: RobotState, full: bool) -> int:
        if table.n == 0:
            return 0
        metric = self._metric(table)
        bound = metric.bound()
        if full or table.grid is None or bound is None:
            mask = metric.mask(table.batch(), state, self)
            mask &= table.alive[: table.n]
            self._diff_full(table, mask)
            return table.n
        # Padded so that float rounding at the boundary can only add candidates.
        rows = table.grid.query(state.pose.x, state.pose.y, bound * (1 + 1e-9) + 1e-9)
        local_rows = rows[metric.mask(table.batch(rows), state, self)] if len(rows) else rows
        self._diff_rows(table, set(local_rows.tolist()))
        return len(rows)

    def _diff_full(self, table: _Table, mask: BoolArray) -> None:
        old = table.focus[: table.n]
        left = np.flatnonzero(old & ~mask).tolist()
        entered = np.flatnonzero(mask & ~old).tolist()
        stayed = [r for r in table.changed if mask[r] and old[r]]
        table.focus[: table.n] = mask
        table.focus_rows.difference_update(left)
        table.focus_rows.update(entered)
        self._emit(table, left, sorted(stayed), entered)

    def _diff_rows(self, table: _Table, local: set[int]) -> None:
        old = table.focus_rows
        left = sorted(old - local)
        entered = sorted(local - old)
        stayed = sorted(table.changed & local & old) if table.changed else []
        if left:
            table.focus[left] = False
        if entered:
            table.focus[entered] = True
        table.focus_rows = local
        self._emit(table, left, stayed, entered)

    def _emit(self, table: _Table, left: list[int], stayed: list[int], entered: list[int]) -> None:
        fm, objs = self._fm, table.objs
        for r in left:
            obj = objs[r]
            assert obj is not None
            fm._delete(obj.id)
        for r in stayed:
            obj = objs[r]
            assert obj is not None
            fm._update(obj)
        for r in entered:
            obj = objs[r]
            assert obj is not None
            fm._insert(obj)
        self._counts[0] += len(entered)
        self._counts[1] += len(stayed)
        self._counts[2] += len(left)
        table.changed.clear()

    # -- keeping the serial copy in sync ----------------------------------------------------
    def _sync(self) -> None:
        try:
            changes = self.world.changes_since(self._version)
        except HistoryTruncatedError:
            self._resync(self.world.snapshot())
            return
        where = self._where
        for change in changes:
            obj = change.obj
            hit = where.get(obj.id)
            # The common case, inlined: an object that stays of its type moves.
            if change.kind == "update" and hit is not None and hit[0].type == obj.type:
                table, row = hit
                table.objs[row] = obj
                table.pending[row] = obj
                table.changed.add(row)
            else:
                self._apply(change)
        if changes:
            self._version = changes[-1].version
        for table in self._tables.values():
            table.flush()

    def _table(self, type_name: str) -> _Table:
        table = self._tables.get(type_name)
        if table is None:
            table = self._tables[type_name] = _Table(type_name)
            table.rebuild_grid(self._metric(table).bound())
        return table

    def _apply(self, change: Change) -> None:
        obj = change.obj
        if change.kind == "delete":
            self._forget(obj.id)
            return
        hit = self._where.get(obj.id)
        if hit is not None and hit[0].type != obj.type:
            self._forget(obj.id)  # an id that changed type moves to another table
            hit = None
        if hit is None:
            table = self._table(obj.type)
            self._where[obj.id] = (table, table.insert(obj))
        else:
            table, row = hit
            table.objs[row] = obj
            table.pending[row] = obj
            table.changed.add(row)

    def _forget(self, object_id: str) -> None:
        table, row = self._where.pop(object_id)
        if table.delete(row):
            self._fm._delete(object_id)
            self._counts[2] += 1

    def _resync(self, snapshot: Snapshot) -> None:
        """Rebuild the mirror from a snapshot when the change log is too short."""
        for object_id in list(self._where):
            if object_id not in snapshot:
                self._forget(object_id)
        for obj in snapshot.values():
            hit = self._where.get(obj.id)
            if hit is None or hit[0].type != obj.type:
                self._apply(Change(snapshot.version, "insert", obj))
            elif hit[0].objs[hit[1]] is not obj:
                self._apply(Change(snapshot.version, "update", obj))
        self._version = snapshot.version
        for table in self._tables.values():
            table.flush()


def algorithm1(
    map_copy: Iterable[WorldObject],
    focused: dict[str, WorldObject],
    is_local: Callable[[WorldObject], bool],
) -> None:
    """One iteration of Algorithm 1's loop, in plain Python (reference semantics).

    ``map_copy`` is SerialCopy(Map); ``focused`` is the focused map, updated
    in place. Objects that have left the world model are deleted too, so that
    afterwards ``focused`` holds exactly the local objects of ``map_copy``.

    >>> from mapfocus.gs import Point
    >>> objs = [WorldObject("a", "item", Point(0, 0)), WorldObject("b", "item", Point(9, 9))]
    >>> fm = {"gone": WorldObject("gone", "item", Point(0, 0))}
    >>> algorithm1(objs, fm, lambda o: o.location.x < 1)
    >>> sorted(fm)
    ['a']
    """
    seen: set[str] = set()
    for obj in map_copy:
        seen.add(obj.id)
        local = is_local(obj)
        if obj.id in focused and local:
            focused[obj.id] = obj  # Update
        elif obj.id in focused:
            del focused[obj.id]  # Delete
        elif local:
            focused[obj.id] = obj  # Insert
    for gone in [k for k in focused if k not in seen]:
        del focused[gone]


def brute_force_focus(
    snapshot: Mapping[str, WorldObject], focus: FocusConfig, state: RobotState
) -> set[str]:
    """``{o in snapshot : IsLocal(o, state)}`` by the scalar metrics: the oracle."""

    class _Ctx:
        def lookup(self, object_id: str) -> WorldObject | None:
            return snapshot.get(object_id)

    ctx = _Ctx()
    return {oid for oid, o in snapshot.items() if focus.is_local(o, state, ctx)}
