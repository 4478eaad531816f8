"""A fast Map Focuser for the small world models robots hold (issue 12).

:class:`~mapfocus.focus.focuser.MapFocuser` was designed for one robot with
100k-1M objects: a pass is a handful of numpy calls per type table. A robot
of a team holds 20-40 objects in a few tables, and there each numpy call
(``flatnonzero``, ``ones``, ``fromiter``, one ``mask`` per metric) costs
about a microsecond whatever the size of its array: the overhead is the
pass. :class:`FastMapFocuser` is a drop-in replacement (a subclass: same
constructor, same ``step``/``refocus``/``full_pass``/``focused_map``/
``current_state``/``lookup``, ``period`` and ``name``) that gives the same
focused map and sends the same listener events, in the same order, after
every pass. It does three things differently:

1. **Plain Python for small tables.** Each metric of the configuration is
   compiled once into a filter over a list of rows (:func:`compile_metric`)
   that computes, per row, exactly what the metric's vectorised ``mask``
   computes, with the same float operations in the same order (``(dx*dx +
   dy*dy) + dz*dz <= r*r``, ``time - timestamp <= ttl``), on the values the
   type table's columns hold (:meth:`~mapfocus.model.worldmodel.TypeTable.row_values`:
   float64 coordinates, NaN for EVERYWHERE). Python floats and numpy
   float64 are the same IEEE doubles and neither fuses operations, so the
   answers agree bit for bit, boundary included. Where ``mask`` is
   ``local`` per object (``addressed_to_me``, ``concerns_within``,
   ``concerns_partner``, user function metrics) the filter calls ``local``,
   as ``mask`` does; ``held_item`` and ``behaviour_in`` are the same
   comparisons inlined. The one function whose Python and numpy versions may
   differ in the last bit is ``atan2`` (numpy may use its own SIMD
   implementation), so the field of view computes its angles with
   ``np.arctan2`` on the rows within range, as its ``mask`` does. The
   filters of a metric's tree are then fused into one generated list
   comprehension (``and``/``or``/``not`` over those comparisons; the metrics
   are pure, so short-circuiting changes nothing). A table larger than
   :data:`SMALL_TABLE` rows (twice that for a metric with no distance
   bound), or whose metric has a ``mask`` of its own that this module does
   not know (a user :class:`~mapfocus.focus.metrics.Metric` subclass), runs
   the reference's numpy code for that table.
   The incremental pass (``refocus``) keeps the reference's candidate rule:
   for a metric with a distance bound, only objects in the grid cells that
   overlap the padded square around the robot can be local (the cell of
   each row is the table's own), so even a user metric whose bound is wrong
   gives the reference's answer.
2. **Skip what cannot change the result.** The model's change log says
   which tables were written since the last pass (none when its version did
   not move; an object that changed type or left counts for the table it
   was seen in); in those, since every write puts a new (immutable) object
   in its row, the rewritten rows are those whose object is not the one
   seen then (a scan by identity). Each compiled
   metric knows which fields of the state it reads (pose, the sign of the
   pose for the field of view's angles, heading, time, held item, partner,
   behaviour, robot id, and the rest of the model for ``concerns_within``'s
   look-ups; user metrics: everything, every pass). When none of them
   changed since a table was last evaluated, only its rewritten rows are
   evaluated; when, besides, none was rewritten, the table is not touched.
   This is exact because a builtin metric is a function of the object, those
   fields and the model alone. Focus off (IsLocal always true) reads no
   field: a pass does work only for the rows written since the last one.
3. **Fewer allocations.** A pass that finds nothing to do allocates
   nothing but the result; :meth:`FastMapFocuser.step` (what a runtime
   runs) builds no :class:`~mapfocus.focus.focuser.FocusStats`.

Events: per table, in table order, the rows that left (ascending), then the
rows that stayed and were rewritten, then those that entered -- the
reference's order -- and deletes, updates and inserts are sent in that
order after the model is released. ``FocusStats.evaluated`` counts the
objects whose IsLocal was computed, which is fewer than the reference's.

The per-table state is the reference's (``_focused``: which rows are in the
focused map, and the version of what it holds), so a table can go from one
path to the other between two passes (when it grows past
:data:`SMALL_TABLE`) without losing anything.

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
>>> focuser = FastMapFocuser(wm.view, cfg, RobotState("r1", Point(0, 0)))
>>> stats = focuser.refocus()
>>> sorted(focuser.focused_map.ids()), stats.evaluated   # "far" is no candidate
(['help', 'near'], 2)
>>> stats = focuser.refocus()                  # nothing changed: nothing evaluated
>>> stats.evaluated
0
>>> stats = focuser.refocus(RobotState("r1", Point(4.5, 0)))   # the robot moved
>>> sorted(focuser.focused_map.ids()), stats.evaluated          # the items near it
(['far', 'help'], 1)
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from itertools import compress
from operator import itemgetter
from typing import Any

import numpy as np

from mapfocus.errors import HistoryTruncatedError
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import (
    _PAD,
    FocusStats,
    MapFocuser,
    StateSource,
    _Events,
    _Focused,
)
from mapfocus.focus.metrics import (
    AddressedToMe,
    All,
    Always,
    AnyOf,
    BehaviourIn,
    ConcernsPartner,
    ConcernsWithin,
    EverywhereMetric,
    FieldOfView,
    HeldItem,
    Metric,
    Not,
    Radius,
    Ttl,
    grid_bound,
)
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.robotstate import RobotState
from mapfocus.model.worldmodel import Cell, TypeTable, WorldModelView
from mapfocus.model.worldobject import WorldObject

__all__ = ["SMALL_TABLE", "FastMapFocuser", "RowFilter", "compile_metric"]

#: A table whose metric has a distance bound runs the reference's numpy code
#: above this many rows, one without a bound above twice as many. Measured
#: (one robot, the shipped metrics, 2 rows rewritten and a 5 cm move per
#: pass, us per pass, reference / fast): a robot table (``radius``: the
#: reference looks only at the grid cells near the robot) 52 / 40 at 100
#: rows, 49 / 54 at 200, 55 / 88 at 400; an item table (``any`` of
#: ``held_item`` and ``all`` of ``radius`` and ``ttl``: no bound, every row
#: is evaluated either way) 66 / 43 at 100, 81 / 67 at 200, 101 / 112 at 400.
SMALL_TABLE = 160

_TWO_PI = 2.0 * math.pi

# -- what a metric may read of the state: indices into a pass's key tuple ----------------
_PX, _PY, _PZ, _SX, _SY, _HEADING, _TIME, _HELD, _PARTNER, _BEHAVIOUR, _ROBOT, _MODEL, \
    _FULL = range(13)
_POSE2 = frozenset({_PX, _PY})
_POSE3 = frozenset({_PX, _PY, _PZ})


class _Now:
    """What a pass's filters read: the state, as the reference's numpy sees it
    (``float`` is what numpy does to a Python number it meets), and the context."""

    __slots__ = ("ctx", "fx", "fy", "fz", "heading", "state", "time")

    def __init__(self) -> None:
        self.fx = self.fy = self.fz = self.heading = self.time = 0.0
        self.state = RobotState("")
        self.ctx: Any = None

    def set(self, state: RobotState, ctx: Any) -> None:
        p = state.pose
        self.fx, self.fy, self.fz = float(p.x), float(p.y), float(p.z)
        self.heading, self.time = float(state.heading), float(state.time)
        self.state, self.ctx = state, ctx


class _Rows:
    """A plain-Python copy of one type table: per row, the object, its column
    values, its grid cell and the version of its last write, as last seen."""

    __slots__ = ("cells", "objs", "ts", "vers", "xs", "ys", "zs")

    def __init__(self) -> None:
        self.objs: list[WorldObject | None] = []
        self.xs: list[float] = []
        self.ys: list[float] = []
        self.zs: list[float] = []
        self.ts: list[float] = []
        self.cells: list[Cell | None] = []
        self.vers: list[int] = []

    def refresh(self, table: TypeTable, everything: bool,
                where: dict[str, str]) -> list[int]:
        """Bring the copy up to date; the rows whose object changed, ascending
        (every row when ``everything``). ``where`` (id -> type of the table
        whose copy holds it) follows."""
        cur = table.objects()
        old = self.objs
        if everything:
            dirty = list(range(len(cur)))
        else:
            dirty = [r for r, (a, b) in enumerate(zip(cur, old, strict=False))
                     if a is not b]
            if len(cur) > len(old):
                dirty.extend(range(len(old), len(cur)))
            elif not dirty:
                return dirty  # the usual case: this table was not written
        if len(cur) > len(old):
            grow = len(cur) - len(old)
            for col in (self.xs, self.ys, self.zs, self.ts):
                col.extend([math.nan] * grow)
            self.cells.extend([None] * grow)
            self.vers.extend([0] * grow)
        values = table.row_values
        xs, ys, zs, ts, cells, vers = self.xs, self.ys, self.zs, self.ts, self.cells, self.vers
        name, n_old = table.type, len(old)
        for r in dirty:
            _, xs[r], ys[r], zs[r], ts[r], cells[r], vers[r] = values(r)
            gone = old[r] if r < n_old else None
            if gone is not None and where.get(gone.id) == name:
                del where[gone.id]
            new = cur[r]
            if new is not None:
                where[new.id] = name
        self.objs = cur
        return dirty


# -- compiled metrics ------------------------------------------------------------------
class RowFilter:
    """A metric compiled for :class:`FastMapFocuser`: :meth:`keep` returns the
    rows (ascending, a subsequence of ``rows``) where the metric holds.

    ``reads`` is what it reads of the state (indices of the pass key);
    ``volatile`` means it may read anything (a user metric) and is evaluated
    every pass.
    """

    __slots__ = ("reads", "volatile")

    def __init__(self, reads: frozenset[int] = frozenset(), volatile: bool = False) -> None:
        self.reads, self.volatile = reads, volatile

    def keep(self, rows: list[int], t: _Rows, now: _Now) -> list[int]:
        return rows  # everywhere, always

    def expr(self, gen: _Gen) -> str:
        """A Python expression true for row ``r`` where the metric holds (see
        :func:`_fuse`); the same comparisons as :meth:`keep`."""
        return "True"

    def fused(self) -> Callable[[list[int], _Rows, _Now], list[int]]:
        """:meth:`keep` as one generated comprehension (:func:`_fuse`)."""
        return _fuse(self)


class _Radius(RowFilter):
    __slots__ = ("dims", "r2")

    def __init__(self, m: Radius) -> None:
        super().__init__(_POSE3 if m.dims == 3 else _POSE2)
        self.r2, self.dims = m.distance * m.distance, m.dims

    def keep(self, rows: list[int], t: _Rows, now: _Now) -> list[int]:
        # Radius.mask: d2 = dx*dx; d2 += dy*dy; (d2 += dz*dz); d2 <= r*r.
        xs, ys, px, py, r2 = t.xs, t.ys, now.fx, now.fy, self.r2
        if self.dims != 3:  # as Radius.mask: 3D only when dims is 3
            return [r for r in rows if (dx := xs[r] - px) * dx + (dy := ys[r] - py) * dy <= r2]
        zs, pz = t.zs, now.fz
        return [r for r in rows
                if (dx := xs[r] - px) * dx + (dy := ys[r] - py) * dy
                + (dz := zs[r] - pz) * dz <= r2]

    def expr(self, gen: _Gen) -> str:
        d2 = "(dx := xs[r] - px) * dx + (dy := ys[r] - py) * dy"
        if self.dims == 3:
            d2 += " + (dz := zs[r] - pz) * dz"
        return f"({d2} <= {gen.const(self.r2)})"


class _Fov(RowFilter):
    __slots__ = ("half", "r2")

    def __init__(self, m: FieldOfView) -> None:
        # atan2(0, -0.0) is pi, atan2(0, 0.0) is 0: the sign of the pose matters.
        super().__init__(_POSE2 | {_SX, _SY, _HEADING})
        self.r2, self.half = m.range * m.range, m.half_angle

    def keep(self, rows: list[int], t: _Rows, now: _Now) -> list[int]:
        xs, ys, px, py, r2 = t.xs, t.ys, now.fx, now.fy, self.r2
        near = [r for r in rows if (dx := xs[r] - px) * dx + (dy := ys[r] - py) * dy <= r2]
        if not near:
            return near
        # FieldOfView.mask's angle, in numpy as there (np.arctan2 may differ from
        # math.atan2 in the last bit), on the rows within range only.
        dx_ = np.array([xs[r] - px for r in near])
        dy_ = np.array([ys[r] - py for r in near])
        d = np.fmod(np.abs(np.arctan2(dy_, dx_) - now.heading), _TWO_PI)
        d = np.where(d > math.pi, _TWO_PI - d, d)
        return list(compress(near, (d <= self.half).tolist()))

    def expr(self, gen: _Gen) -> str:
        return gen.before(self)  # its angles are computed in numpy, for every row at once


class _Ttl(RowFilter):
    __slots__ = ("seconds",)

    def __init__(self, m: Ttl) -> None:
        super().__init__(frozenset({_TIME}))
        self.seconds = m.seconds

    def keep(self, rows: list[int], t: _Rows, now: _Now) -> list[int]:
        ts, time, s = t.ts, now.time, self.seconds  # Ttl.mask: time - timestamp <= s
        return [r for r in rows if time - ts[r] <= s]

    def expr(self, gen: _Gen) -> str:
        return f"(time - ts[r] <= {gen.const(self.seconds)})"


class _Held(RowFilter):
    __slots__ = ()

    def __init__(self) -> None:
        super().__init__(frozenset({_HELD}))

    def keep(self, rows: list[int], t: _Rows, now: _Now) -> list[int]:
        held, objs = now.state.held_item, t.objs  # HeldItem.local, per object
        if held is None:
            return []
        return [r for r in rows if objs[r].id == held]  # type: ignore[union-attr]

    def expr(self, gen: _Gen) -> str:
        return "(held is not None and objs[r].id == held)"


class _Behaviour(RowFilter):
    __slots__ = ("names",)

    def __init__(self, m: BehaviourIn) -> None:
        super().__init__(frozenset({_BEHAVIOUR}))
        self.names = m.behaviours

    def keep(self, rows: list[int], t: _Rows, now: _Now) -> list[int]:
        return rows if now.state.behaviour in self.names else []

    def expr(self, gen: _Gen) -> str:
        return f"(state.behaviour in {gen.const(self.names)})"


class _Local(RowFilter):
    """A metric whose ``mask`` is its ``local`` per object: call ``local``."""

    __slots__ = ("local",)

    def __init__(self, m: Metric, reads: frozenset[int], volatile: bool = False) -> None:
        super().__init__(reads, volatile)
        self.local = m.local

    def keep(self, rows: list[int], t: _Rows, now: _Now) -> list[int]:
        local, objs, state, ctx = self.local, t.objs, now.state, now.ctx
        return [r for r in rows if local(objs[r], state, ctx)]  # type: ignore[arg-type]

    def expr(self, gen: _Gen) -> str:
        return f"{gen.const(self.local)}(objs[r], state, ctx)"


class _All(RowFilter):
    __slots__ = ("kids",)

    def __init__(self, kids: Sequence[RowFilter]) -> None:
        super().__init__(frozenset().union(*(k.reads for k in kids)),
                         any(k.volatile for k in kids))
        self.kids = tuple(kids)

    def keep(self, rows: list[int], t: _Rows, now: _Now) -> list[int]:
        # All.mask ands every child's mask; the metrics are pure, so a row one
        # child rejects need not be shown to the others.
        for k in self.kids:
            if not rows:
                break
            rows = k.keep(rows, t, now)
        return rows

    def expr(self, gen: _Gen) -> str:
        return "(" + " and ".join(k.expr(gen) for k in self.kids) + ")"


class _Any(RowFilter):
    __slots__ = ("kids",)

    def __init__(self, kids: Sequence[RowFilter]) -> None:
        super().__init__(frozenset().union(*(k.reads for k in kids)),
                         any(k.volatile for k in kids))
        self.kids = tuple(kids)

    def keep(self, rows: list[int], t: _Rows, now: _Now) -> list[int]:
        found: set[int] = set()
        rest = rows
        for k in self.kids:
            if not rest:
                break
            got = k.keep(rest, t, now)
            if got:
                found.update(got)
                rest = [r for r in rest if r not in found]
        return [r for r in rows if r in found] if found else []

    def expr(self, gen: _Gen) -> str:
        return "(" + " or ".join(k.expr(gen) for k in self.kids) + ")"


class _Not(RowFilter):
    __slots__ = ("kid",)

    def __init__(self, kid: RowFilter) -> None:
        super().__init__(kid.reads, kid.volatile)
        self.kid = kid

    def keep(self, rows: list[int], t: _Rows, now: _Now) -> list[int]:
        got = self.kid.keep(rows, t, now)
        if not got:
            return rows
        out = set(got)
        return [r for r in rows if r not in out]

    def expr(self, gen: _Gen) -> str:
        return f"(not {self.kid.expr(gen)})"


class _Gen:
    """The constants and the filters computed before the comprehension of a
    fused filter (:func:`_fuse`)."""

    def __init__(self) -> None:
        self.names: dict[str, Any] = {}
        self.first: list[str] = []

    def const(self, value: Any) -> str:
        name = f"c{len(self.names)}"
        self.names[name] = value
        return name

    def before(self, f: RowFilter) -> str:
        name = f"s{len(self.first)}"
        self.first.append(f"{name} = set({self.const(f)}.keep(rows, t, now))")
        return f"(r in {name})"


#: What a fused filter may read, in the order it loads it.
_LOADS = (("xs", "t.xs"), ("ys", "t.ys"), ("zs", "t.zs"), ("ts", "t.ts"), ("objs", "t.objs"),
          ("px", "now.fx"), ("py", "now.fy"), ("pz", "now.fz"), ("time", "now.time"),
          ("state", "now.state"), ("ctx", "now.ctx"), ("held", "state.held_item"))


def _fuse(f: RowFilter) -> Callable[[list[int], _Rows, _Now], list[int]]:
    """``f.keep`` as one generated list comprehension over the rows.

    The tree of filters becomes one boolean expression per row, ``and``/``or``/
    ``not`` for ``all``/``any``/``not``, its leaves the very comparisons the
    filters make (:meth:`RowFilter.expr`), so a row costs one pass of the
    interpreter instead of one list per node; short-circuiting changes
    nothing, the metrics being pure functions. A field of view, whose
    angles numpy computes, is evaluated first over all the rows.

    >>> fused = All([Radius(2.0, dims=2), Ttl(30)])
    >>> print(_fuse(compile_metric(fused)).source)  # doctest: +NORMALIZE_WHITESPACE
    def keep(rows, t, now):
        xs = t.xs
        ys = t.ys
        ts = t.ts
        px = now.fx
        py = now.fy
        time = now.time
        return [r for r in rows if (((dx := xs[r] - px) * dx + (dy := ys[r] - py) * dy
                                     <= c0) and (time - ts[r] <= c1))]
    """
    gen = _Gen()
    cond = f.expr(gen)
    used = set(re.findall(r"[a-z]+", cond))
    # Load only what the condition reads: a table's pass is a few microseconds.
    loads = [(name, src) for name, src in _LOADS if name in used or (
        name in ("state", "ctx") and used & {"held", "state", "ctx"})]
    lines = ["def keep(rows, t, now):",
             *(f"    {name} = {src}" for name, src in loads),
             *(f"    {line}" for line in gen.first),
             f"    return [r for r in rows if {cond}]"]
    source = "\n".join(lines)
    namespace: dict[str, Any] = dict(gen.names)
    exec(compile(source, "<mapfocus.focus.small fused filter>", "exec"), namespace)
    keep: Any = namespace["keep"]
    keep.source = source
    return keep  # type: ignore[no-any-return]


def compile_metric(metric: Metric) -> RowFilter | None:
    """``metric`` as a :class:`RowFilter`, or None when it (or a part of it) has
    a vectorised ``mask`` this module does not know -- a user subclass -- so
    that only the reference's numpy code may evaluate it.

    Classes are matched exactly: a subclass of a builtin may change anything.

    >>> compile_metric(All([Radius(2.0, dims=2), Ttl(30)])).reads == {_PX, _PY, _TIME}
    True
    >>> class Odd(Radius):
    ...     pass
    >>> compile_metric(AnyOf([HeldItem(), Odd(1.0)])) is None
    True
    """
    kind = type(metric)
    if kind is EverywhereMetric or kind is Always:
        return RowFilter()
    if kind is Radius:
        assert isinstance(metric, Radius)
        return _Radius(metric)
    if kind is FieldOfView:
        assert isinstance(metric, FieldOfView)
        return _Fov(metric)
    if kind is Ttl:
        assert isinstance(metric, Ttl)
        return _Ttl(metric)
    if kind is HeldItem:
        return _Held()
    if kind is BehaviourIn:
        assert isinstance(metric, BehaviourIn)
        return _Behaviour(metric)
    if kind is AddressedToMe:
        return _Local(metric, frozenset({_ROBOT}))
    if kind is ConcernsPartner:
        return _Local(metric, frozenset({_PARTNER}))
    if kind is ConcernsWithin:
        assert isinstance(metric, ConcernsWithin)
        # It looks the concerned object up in the model: any write may change it.
        pose = _POSE3 if metric.dims == 3 else _POSE2
        return _Local(metric, pose | {_ROBOT, _MODEL})
    if kind is All or kind is AnyOf:
        assert isinstance(metric, All | AnyOf)
        kids = [compile_metric(m) for m in metric.metrics]
        if any(k is None for k in kids):
            return None
        ready = [k for k in kids if k is not None]
        return _All(ready) if kind is All else _Any(ready)
    if kind is Not:
        assert isinstance(metric, Not)
        kid = compile_metric(metric.metric)
        return None if kid is None else _Not(kid)
    if kind.mask is Metric.mask:  # a user metric judged by local(): read anything
        return _Local(metric, frozenset(), volatile=True)
    return None


class _Table:
    """The fast path's state for one type table, beside the reference's ``_Focused``:
    the plain-Python copy, the compiled metric, what it last read of the state,
    and the rows it last found local (ascending: the focused map's rows)."""

    __slots__ = ("alive", "bound", "filter", "focused", "keep", "key", "keyof", "local",
                 "metric", "rows", "square", "table", "valid")

    def __init__(self, table: TypeTable, focused: _Focused) -> None:
        self.table, self.focused = table, focused
        self.rows = _Rows()
        self.alive: list[int] = []  # the rows holding an object, ascending
        self.local: list[int] = []  # == sorted(focused.objs) after a fast pass
        self.valid = False  # False: the copy must be rebuilt (new, or the numpy path ran)
        self.metric: Metric | None = None
        self.filter: RowFilter | None = None
        self.keep: Callable[[list[int], _Rows, _Now], list[int]] = _keep_none
        self.bound: float | None = None
        self.keyof: Callable[[tuple[Any, ...]], Any] = _fresh_key
        self.key: Any = _UNSEEN
        self.square = (0, -1, 0, -1)

    def use(self, metric: Metric) -> None:
        self.metric = metric
        self.filter = f = compile_metric(metric)
        self.bound = grid_bound(metric)
        self.key = _UNSEEN
        if f is None:
            return
        self.keep = f.fused()
        reads = set(f.reads) | {_FULL}
        if self.bound is not None:  # which rows are candidates depends on the pose
            reads |= _POSE2
        self.keyof = _fresh_key if f.volatile else itemgetter(*sorted(reads))


_UNSEEN = object()
_NONE: list[int] = []


def _keep_none(rows: list[int], t: _Rows, now: _Now) -> list[int]:
    return _NONE


def _fresh_key(_: tuple[Any, ...]) -> Any:
    return object()  # equal to no earlier key: evaluate every pass


class FastMapFocuser(MapFocuser):
    """A :class:`~mapfocus.focus.focuser.MapFocuser` for small world models
    (see the module docstring): the same focused map and the same events after
    every pass, in plain Python, evaluating only what may have changed."""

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
        super().__init__(world, focus, state, focused_map=focused_map, period=period, name=name,
                         incremental=incremental)
        self._columns = self.world.columns()
        self._order: list[_Table] = []  # one per type table, in the model's order
        self._config: FocusConfig | None = None  # what the tables' metrics come from
        self._seen = -1  # the model version of the last pass
        self._where: dict[str, str] = {}  # object id -> the type whose copy holds it
        self._now = _Now()

    def step(self, t: float) -> None:
        """One period of the active entity: refocus with the runtime's time."""
        state = self.current_state()
        if state.time != t:
            state = state.advanced(t)
        if self._suspect:  # the last pass failed: this one repairs
            self.full_pass(state)
            return
        try:
            self._fast(state, not self.incremental, False)
        except BaseException:
            self._failed()
            raise

    def _pass(self, state: RobotState | None, *, full: bool) -> FocusStats:
        try:
            stats = self._fast(state, full, True)
        except BaseException:
            self._failed()
            raise
        assert stats is not None
        return stats

    def _failed(self) -> None:
        """A pass raised (a user metric, say) after it may have changed some
        tables' state: rebuild every table's copy from the reference's state at
        the next pass, and let the next full pass repair the map."""
        self._suspect = True
        for tab in self._order:
            tab.valid = False

    def _fast(self, state: RobotState | None, full: bool, stats: bool) -> FocusStats | None:
        if state is None:
            state = self.current_state()
        elif not callable(self._state):
            self._state = state
        deletes: list[str] = []
        updates: list[WorldObject] = []
        inserts: list[WorldObject] = []
        evaluated = 0
        with self._columns as model:
            version = model.version
            moved = version != self._seen
            seen, self._seen = self._seen, version
            order = self._order
            touched: set[str] | None = None  # the types written since the last pass
            if moved:
                tables = model.tables()
                if len(tables) != len(order):  # tables are only ever added, at the end
                    for table in tables[len(order):]:
                        focused = self._focused.get(table.type)
                        if focused is None:
                            focused = self._focused[table.type] = _Focused()
                        tab = _Table(table, focused)
                        if self.focus is self._config:
                            tab.use(self.focus.metric_for(table.type))
                        order.append(tab)
                touched = self._touched(seen)
            if self.focus is not self._config:
                self._config = focus = self.focus
                for tab in order:
                    tab.use(focus.metric_for(tab.table.type))
            p = state.pose
            key = (p.x, p.y, p.z, math.copysign(1.0, p.x), math.copysign(1.0, p.y),
                   state.heading, state.time, state.held_item, state.partner, state.behaviour,
                   state.robot_id, version, full)
            now = self._now
            now.set(state, self)
            events: _Events | None = None
            limit = SMALL_TABLE
            for tab in order:
                table = tab.table
                if tab.filter is None or table.n > (limit if tab.bound is not None
                                                    else 2 * limit):
                    if events is None:
                        events = _Events(deletes, updates, inserts)
                    evaluated += self._focus_table(table, tab.focused, state, full, events)
                    tab.valid = False
                    continue
                if not tab.valid:
                    dirty = tab.rows.refresh(table, True, self._where)
                    tab.alive = [r for r, o in enumerate(tab.rows.objs) if o is not None]
                    tab.local = sorted(tab.focused.objs)
                    tab.valid, tab.key = True, _UNSEEN
                elif moved and (touched is None or table.type in touched):
                    dirty = tab.rows.refresh(table, False, self._where)
                    if dirty:
                        tab.alive = [r for r, o in enumerate(tab.rows.objs) if o is not None]
                else:
                    dirty = _NONE
                k = tab.keyof(key)
                if k != tab.key:
                    tab.key = k
                    evaluated += self._all_rows(tab, dirty, now, full, deletes, updates,
                                                inserts)
                elif dirty:
                    evaluated += self._some_rows(tab, dirty, now, full, deletes, updates,
                                                 inserts)
        # Published whole, after the world model is released; then the listeners.
        self._fm._apply(deletes, updates, inserts)
        if not stats:
            return None
        return FocusStats(version, evaluated, len(inserts), len(updates), len(deletes), full)

    def _touched(self, since: int) -> set[str] | None:
        """The types whose tables were written since version ``since`` (None: all,
        when the change log no longer reaches back): the new value's type and,
        for an object that changed type or left, the type it was seen in."""
        try:
            changes = self.world.changes_since(since)
        except HistoryTruncatedError:
            return None
        where = self._where
        out = set()
        for change in changes:
            obj = change.obj
            out.add(obj.type)
            was = where.get(obj.id)
            if was is not None:
                out.add(was)
        return out

    # -- one table --------------------------------------------------------------------
    @staticmethod
    def _candidates(tab: _Table, rows: list[int], full: bool, now: _Now,
                    fresh: bool) -> list[int]:
        """The ``rows`` (alive) that the reference would evaluate: all of them, or
        for a bounded metric in an incremental pass only those in the grid cells
        ``rows_near`` returns (the same arithmetic on the same values)."""
        if tab.bound is None or full:
            return rows
        if fresh:
            radius = tab.bound * (1 + _PAD) + _PAD
            s = tab.table.cell_size
            pose = now.state.pose
            tab.square = (math.floor((pose.x - radius) / s), math.floor((pose.x + radius) / s),
                          math.floor((pose.y - radius) / s), math.floor((pose.y + radius) / s))
        x0, x1, y0, y1 = tab.square
        cells = tab.rows.cells
        return [r for r in rows
                if (c := cells[r]) is not None and x0 <= c[0] <= x1 and y0 <= c[1] <= y1]

    def _all_rows(self, tab: _Table, dirty: list[int], now: _Now, full: bool,
                  deletes: list[str], updates: list[WorldObject],
                  inserts: list[WorldObject]) -> int:
        """Evaluate every candidate row (what the metric reads of the state changed)."""
        assert tab.filter is not None
        rows = (tab.alive if tab.bound is None or full
                else self._candidates(tab, tab.alive, full, now, True))
        local = tab.keep(rows, tab.rows, now) if rows else _NONE
        before = tab.local
        if local == before:  # the same rows: only rewritten ones can send events
            if dirty:
                held = tab.focused.objs
                stayed = [r for r in dirty if r in held]
                if stayed:
                    self._apply(tab, _NONE, stayed, _NONE, deletes, updates, inserts)
            return len(rows)
        inside = set(local)
        held = tab.focused.objs
        left = [r for r in before if r not in inside]
        entered = [r for r in local if r not in held]
        if dirty:
            changed = set(dirty)
            stayed = [r for r in local if r in held and r in changed]
        else:
            stayed = _NONE
        tab.local = local if local is not rows else list(local)
        self._apply(tab, left, stayed, entered, deletes, updates, inserts)
        return len(rows)

    def _some_rows(self, tab: _Table, dirty: list[int], now: _Now, full: bool,
                   deletes: list[str], updates: list[WorldObject],
                   inserts: list[WorldObject]) -> int:
        """Evaluate the rewritten rows only (nothing the metric reads changed)."""
        assert tab.filter is not None
        objs = tab.rows.objs
        rows = self._candidates(tab, [r for r in dirty if objs[r] is not None], full, now,
                                False)
        inside = set(tab.keep(rows, tab.rows, now)) if rows else set()
        held = tab.focused.objs
        left = [r for r in dirty if r in held and r not in inside]
        stayed = [r for r in dirty if r in held and r in inside]
        entered = [r for r in dirty if r in inside and r not in held]
        if left or entered:
            gone = set(left)
            tab.local = sorted([r for r in tab.local if r not in gone] + entered)
        if left or stayed or entered:
            self._apply(tab, left, stayed, entered, deletes, updates, inserts)
        return len(rows)

    @staticmethod
    def _apply(tab: _Table, left: list[int], stayed: list[int], entered: list[int],
               deletes: list[str], updates: list[WorldObject],
               inserts: list[WorldObject]) -> None:
        """MapFocuser._diff on the plain-Python copy (the same events, in the same
        order), keeping the reference's mask and versions for its numpy path."""
        focused = tab.focused
        mask = focused.fit(tab.table.n)
        held, ver = focused.objs, focused.ver
        objs, vers = tab.rows.objs, tab.rows.vers
        for r in left:
            deletes.append(held.pop(r).id)
            mask[r] = False
        for r in stayed:
            cur = objs[r]
            prev = held[r]
            ver[r] = vers[r]
            if cur is prev or cur is None:
                continue
            if cur.id == prev.id:
                updates.append(cur)
            else:  # the row was reused by another object since the last pass
                deletes.append(prev.id)
                inserts.append(cur)
            held[r] = cur
        for r in entered:
            obj = objs[r]
            if obj is not None:
                inserts.append(obj)
                held[r] = obj
                ver[r] = vers[r]
                mask[r] = True
