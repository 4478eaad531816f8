"""The Map Focuser: Algorithm 1 of the paper, as an active entity.

The focuser only reads the world model. For each pass it holds the model
still (:meth:`~mapfocus.model.worldmodel.WorldModelView.reading`: the writer
waits, so the pass sees one consistent version, the paper's SerialCopy)
and reads its columns -- coordinates and timestamps in numpy arrays, one
table per object type, with a spatial grid -- then calls Insert, Update and
Delete on the :class:`~mapfocus.model.focusedmap.FocusedMap` exactly as
Algorithm 1 does, after releasing the model, as one pass that the map
publishes at once (a reader in another thread sees the map before the pass
or after it, never half of it; its listeners run after). After any pass the
focused map is exactly ``{o in world model : IsLocal(o, state)}``; a listener
that raises cannot change that, and :meth:`MapFocuser.full_pass` also
repairs a map written behind the focuser's back.

Two ways to run a pass, with the same result:

* :meth:`MapFocuser.full_pass` evaluates every object of every type: the
  metric's vectorised mask over the whole mirror (Algorithm 1's loop, in
  numpy);
* :meth:`MapFocuser.refocus` (what :meth:`~MapFocuser.step` runs) is
  incremental: for a type whose metric has a distance
  :meth:`~mapfocus.focus.metrics.Metric.bound` it evaluates only the objects in
  the grid cells around the robot (and those it had in focus), since no
  object farther away can be local; its cost depends on the size of the
  neighbourhood and of the focused map, not on the size of the model.
  Types without a bound (everywhere, intentions, TTL alone, ``not``) are
  evaluated in full every pass, so time-, heading- and state-dependent
  locality is always current.

Update events are emitted for objects that stay local and whose value
changed since the last pass (Algorithm 1 calls Update on every local object;
updating an unchanged one is a no-op, so no event is sent for it). Within a
pass, deletes come first, then updates, then inserts.

:func:`mapfocus.testing.algorithm1` is the reference semantics in plain Python, used by the
tests as an oracle and by ``mapfocus bench focus`` as the baseline.

>>> from mapfocus.model.space import Point, EVERYWHERE
>>> from mapfocus.focus.metrics import Radius, EverywhereMetric
>>> from mapfocus.focus.config import FocusConfig
>>> from mapfocus.model.modeler import WorldModeler, Insert
>>> from mapfocus.model.robotstate import RobotState
>>> from mapfocus.model.worldobject import WorldObject
>>> wm = WorldModeler()
>>> _ = wm.apply([Insert(WorldObject("near", "item", Point(1, 0))),
...               Insert(WorldObject("far", "item", Point(5, 0))),
...               Insert(WorldObject("help", "communication", EVERYWHERE))])
>>> cfg = FocusConfig({"item": Radius(1.5), "communication": EverywhereMetric()})
>>> focuser = MapFocuser(wm.view, cfg, RobotState("r1", Point(0, 0)))
>>> stats = focuser.refocus()
>>> sorted(focuser.focused_map.ids())
['help', 'near']
>>> stats = focuser.refocus(RobotState("r1", Point(4.5, 0)))   # the robot moved
>>> sorted(focuser.focused_map.ids())
['far', 'help']
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from mapfocus.focus.config import FocusConfig
from mapfocus.focus.metrics import FocusContext, grid_bound
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.robotstate import RobotState
from mapfocus.model.worldmodel import BoolArray, IntArray, TypeTable, WorldModelView
from mapfocus.model.worldobject import WorldObject

__all__ = ["FocusStats", "MapFocuser", "StateSource"]

StateSource = RobotState | Callable[[], RobotState]

#: Grid queries are padded so that float rounding at the boundary can only
#: add candidates (the metric then decides exactly).
_PAD = 1e-9


@dataclass(frozen=True)
class FocusStats:
    """What one pass did: how many objects it evaluated and the events it sent."""

    version: int
    evaluated: int
    inserted: int
    updated: int
    deleted: int
    full: bool


@dataclass
class _Events:
    deletes: list[str] = field(default_factory=list)
    updates: list[WorldObject] = field(default_factory=list)
    inserts: list[WorldObject] = field(default_factory=list)


class _Focused:
    """What the focused map holds from one type table: row -> object, and the
    same rows as a mask for the vectorised full pass."""

    __slots__ = ("mask", "objs", "ver")

    def __init__(self) -> None:
        self.mask = np.zeros(64, dtype=np.bool_)
        self.ver = np.zeros(64, dtype=np.int64)  # version of the object held, per row
        self.objs: dict[int, WorldObject] = {}

    def fit(self, n: int) -> BoolArray:
        if len(self.mask) < n:
            size = max(n, 2 * len(self.mask))
            grown = np.zeros(size, dtype=np.bool_)
            grown[: len(self.mask)] = self.mask
            self.mask = grown
            ver = np.zeros(size, dtype=np.int64)
            ver[: len(self.ver)] = self.ver
            self.ver = ver
        return self.mask[:n]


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
        self.focus = focus
        self._state = state
        self._fm = FocusedMap() if focused_map is None else focused_map
        self._focused: dict[str, _Focused] = {}
        # True when the map may not hold what the per-table state says: it came
        # with objects the focuser did not put there, or a pass failed between
        # evaluating and publishing. The next full pass repairs it.
        self._suspect = self._fm.version != 0

    # -- public ------------------------------------------------------------------
    @property
    def focused_map(self) -> FocusedMap:
        return self._fm

    def current_state(self) -> RobotState:
        return self._state() if callable(self._state) else self._state

    def lookup(self, object_id: str) -> WorldObject | None:
        return self.world.get(object_id)

    def step(self, t: float) -> None:
        """One period of the active entity: refocus with the runtime's time."""
        state = self.current_state()
        if state.time != t:
            state = state.advanced(t)
        self.refocus(state)

    def refocus(self, state: RobotState | None = None) -> FocusStats:
        """Bring the focused map up to date: incremental unless disabled, and a
        repairing :meth:`full_pass` after a pass that failed."""
        if self._suspect:
            return self.full_pass(state)
        return self._pass(state, full=not self.incremental)

    def full_pass(self, state: RobotState | None = None) -> FocusStats:
        """Algorithm 1 over every object of the serial copy, then a repair.

        A pass trusts that the focused map holds what the focuser put in it.
        When that may be false -- the map was written behind the focuser's back
        (:attr:`~mapfocus.model.focusedmap.FocusedMap.written_out_of_band`),
        came with objects of its own, or an earlier pass failed between
        evaluating and publishing -- a full pass then compares the map with
        what it found and sends the events that make the map exactly the local
        set again (counted in the stats). Otherwise it costs nothing more.
        """
        fm = self._fm
        suspect = self._suspect or fm.written_out_of_band
        stats = self._pass(state, full=True)
        if not suspect:
            return stats
        deleted, updated, inserted = self._repair()
        self._suspect = fm.written_out_of_band = False
        if deleted or updated or inserted:
            stats = replace(stats, deleted=stats.deleted + deleted,
                            updated=stats.updated + updated, inserted=stats.inserted + inserted)
        return stats

    def _repair(self) -> tuple[int, int, int]:
        """Make the focused map what the per-table state says it holds; the
        events sent (deletes, updates, inserts), none when it already is."""
        held = self._focused.values()
        actual = self._fm.snapshot()
        # Rows in ascending order, so that both focusers repair alike.
        want = {o.id: o for f in held for _, o in sorted(f.objs.items())}
        deletes = [oid for oid in actual if oid not in want]
        updates = [o for oid, o in want.items() if oid in actual and actual[oid] is not o]
        inserts = [o for oid, o in want.items() if oid not in actual]
        self._fm._apply(deletes, updates, inserts)
        return len(deletes), len(updates), len(inserts)

    # -- the pass --------------------------------------------------------------------
    def _pass(self, state: RobotState | None, *, full: bool) -> FocusStats:
        if state is None:
            state = self.current_state()
        elif not callable(self._state):
            self._state = state
        events = _Events()
        evaluated = 0
        try:
            with self.world.reading() as model:
                version = model.version
                for table in model.tables():
                    focused = self._focused.get(table.type)
                    if focused is None:
                        focused = self._focused[table.type] = _Focused()
                    evaluated += self._focus_table(table, focused, state, full, events)
        except BaseException:  # a metric raised: tables done so far were not published
            self._suspect = True
            raise
        # Published whole, after the world model is released; then the listeners.
        self._fm._apply(events.deletes, events.updates, events.inserts)
        return FocusStats(version, evaluated, len(events.inserts), len(events.updates),
                          len(events.deletes), full)

    def _focus_table(self, table: TypeTable, focused: _Focused, state: RobotState, full: bool,
                     events: _Events) -> int:
        metric = self.focus.metric_for(table.type)
        bound = grid_bound(metric)
        old_mask = focused.fit(table.n)
        if full or bound is None:
            mask = metric.mask(table.batch(), state, self)
            mask &= table.alive()
            flips = np.flatnonzero(mask ^ old_mask)  # few rows: only what changed
            now_in = mask[flips]
            entered = flips[now_in].tolist()
            left = flips[~now_in].tolist()
            # Of the rows that stay, only those written since we took them can change.
            both = np.flatnonzero(mask & old_mask)
            stayed: Iterable[int] = both[table.versions()[both] != focused.ver[both]].tolist()
            old_mask[:] = mask
            evaluated = table.n
        else:
            pose = state.pose
            rows: IntArray = table.rows_near(pose.x, pose.y, bound * (1 + _PAD) + _PAD)
            evaluated = len(rows)
            if evaluated:
                rows = rows[metric.mask(table.batch(rows), state, self)]
            local = set(rows.tolist())
            held = focused.objs.keys()
            left = sorted(held - local)
            entered = sorted(local - held)
            stayed = sorted(held & local)
            old_mask[left] = False
            old_mask[entered] = True
        self._diff(table, focused, left, stayed, entered, events)
        return evaluated

    @staticmethod
    def _diff(table: TypeTable, focused: _Focused, left: Iterable[int], stayed: Iterable[int],
              entered: Iterable[int], events: _Events) -> None:
        objs, ver, versions = focused.objs, focused.ver, table.versions()
        for r in left:
            events.deletes.append(objs.pop(r).id)
        for r in stayed:
            cur = table.object(r)
            prev = objs[r]
            ver[r] = versions[r]
            if cur is prev or cur is None:
                continue
            if cur.id == prev.id:
                events.updates.append(cur)
            else:  # the row was reused by another object since the last pass
                events.deletes.append(prev.id)
                events.inserts.append(cur)
            objs[r] = cur
        for r in entered:
            obj = table.object(r)
            if obj is not None:
                events.inserts.append(obj)
                objs[r] = obj
                ver[r] = versions[r]


def __getattr__(name: str) -> Any:
    # 0.1 kept the test oracles here; they are in mapfocus.testing now.
    if name in ("algorithm1", "brute_force_focus"):
        import warnings

        from mapfocus import testing

        warnings.warn(f"mapfocus.focus.focuser.{name} is deprecated since 0.2; "
                      f"import mapfocus.testing.{name}", DeprecationWarning, stacklevel=2)
        return getattr(testing, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
