"""The small-map workload of ``mapfocus bench focus``: many robots, each a small world model.

What users run is not one robot with a million objects but a team: each
robot's Map Focuser refocuses 20 times a second over a world model of a few
dozen objects (issue 12). This module measures that workload, per robot-pass,
four ways on the same data:

(a) today's per-robot path: one :class:`~mapfocus.focus.focuser.MapFocuser`
    per robot over its own :class:`~mapfocus.model.modeler.WorldModeler`, as
    :mod:`mapfocus.robot.team` builds them -- the incremental
    :meth:`~mapfocus.focus.focuser.MapFocuser.refocus` the team runs, and a
    :meth:`~mapfocus.focus.focuser.MapFocuser.full_pass`;
(b) the plain-Python reference: :func:`mapfocus.testing.algorithm1` over the
    robot's serial copy with the scalar IsLocal of the same metrics;
(c) the floor of a batched design: one numpy computation over every robot's
    objects at once, a structure of arrays (positions, timestamps, owner
    index, per-row metric parameters) giving every robot's IsLocal mask and
    the rows whose locality flipped. It is a prototype inside the benchmark
    only, and every pass asserts that it gives the same focused maps as (a)
    and (b);
(d) the fast per-robot focuser, :class:`~mapfocus.focus.small.FastMapFocuser`
    (plain Python for small tables, skipping what cannot change), whose
    :meth:`~mapfocus.focus.focuser.MapFocuser.refocus` is checked, at every
    pass, to give the same focused map, in the same order, as (a)'s.

The workload (:func:`build`): ``robots`` robots, each with ``n`` objects in a
10 x 10 m arena centred on it -- one home, ``max(2, n // 20)`` communications
located EVERYWHERE, ``n // 10`` other robots, the rest items -- with the
shipped metrics of ``rules/focus.yaml`` loaded by the rule loader, as the
robots load them. Items were last seen up to 45 s ago and communications up
to 15 s ago, so the TTLs of 30 s and 10 s both bite; three robots in ten hold
one of their items, so ``held_item`` is exercised. Between passes (the team's
period, 0.05 s) every robot moves 0.05 m (1 m/s) on a random walk of its
heading and its sensors re-sight ``CHANGES`` of its items and robots (a small
displacement, timestamp now), applied by its World Modeler before the pass
and not timed (the writer's cost is reported apart).

What (c) covers: the distance and time metrics -- ``radius`` (2 or 3 dims),
``ttl``, ``everywhere``, ``always`` (focus off), their ``all`` and ``any`` of a
``held_item`` with one such conjunction -- compiled per type into per-row
parameters when an object is written (:func:`soa_form`). It leaves out the
metrics that read attributes or other objects -- ``addressed_to_me``,
``concerns_within``, ``concerns_partner``, ``behaviour_in``, ``fov``, ``not``
and user function metrics -- so the workload holds no intentions (the only
shipped type that uses them); a batched engine would evaluate those per
object. It also leaves out turning flips into focused-map events (the
objects, Update detection) and maintaining the arrays, which (a) does inside
its pass: it is a floor, not an engine.

>>> r = run(sizes=(12,), robots=3, passes=2, seed=1)
>>> case = r[0]
>>> case.n_objects, case.robots, case.masks_checked
(12, 3, 9)
>>> case.refocus_us > 0 and case.batched_us > 0
True
"""

from __future__ import annotations

import gc
import math
import statistics
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from mapfocus.errors import MapFocusError
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.metrics import (
    All,
    Always,
    AnyOf,
    EverywhereMetric,
    HeldItem,
    Metric,
    Radius,
    Ttl,
)
from mapfocus.focus.small import FastMapFocuser
from mapfocus.lang.rules import load_rules
from mapfocus.model.modeler import Insert, Upsert, WorldModeler
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.testing import algorithm1

__all__ = [
    "ARENA",
    "CHANGES",
    "FOCUS_RULES",
    "PERIOD",
    "ROBOTS",
    "SIZES",
    "STEP",
    "Batched",
    "SmallMapCase",
    "UnsupportedMetricError",
    "Workload",
    "build",
    "report",
    "run",
    "soa_form",
]

#: The shipped focus metrics, loaded as the robots load them.
FOCUS_RULES = Path(__file__).resolve().parents[2] / "rules" / "focus.yaml"
SIZES = (20, 50, 100, 200)
ROBOTS = 100
ARENA = 10.0
#: The team's focuser period (``TeamOptions.focuser_period``) and the move per pass.
PERIOD = 0.05
STEP = 0.05
#: Items and robots each robot re-sights between two passes.
CHANGES = 2
_T0 = 100.0

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]


class UnsupportedMetricError(MapFocusError):
    """A metric the batched prototype does not implement."""


@dataclass(frozen=True)
class _Form:
    """One type's metric as ``held_item OR (distance <= r AND age <= ttl)``."""

    r2: float = math.inf  # squared radius; inf: no distance condition
    dims: int = 2
    ttl: float = math.inf
    heldable: bool = False


def soa_form(metric: Metric) -> _Form:
    """Compile ``metric`` into the batched prototype's per-row parameters.

    Raises :class:`UnsupportedMetricError` for what the prototype leaves out.

    >>> soa_form(All([Radius(2.0, dims=2), Ttl(30)]))
    _Form(r2=4.0, dims=2, ttl=30.0, heldable=False)
    >>> soa_form(AnyOf([HeldItem(), Radius(1.0)])).heldable
    True
    """
    if isinstance(metric, EverywhereMetric | Always):
        return _Form()
    if isinstance(metric, Radius):
        return _Form(r2=metric.distance * metric.distance, dims=metric.dims)
    if isinstance(metric, Ttl):
        return _Form(ttl=metric.seconds)
    if isinstance(metric, All):
        form = _Form()
        for child in metric.metrics:
            part = soa_form(child)
            if part.heldable:
                raise UnsupportedMetricError("held_item inside all")
            if part.r2 != math.inf:
                if form.r2 != math.inf:
                    raise UnsupportedMetricError("two radii in one all")
                form = _Form(part.r2, part.dims, form.ttl)
            form = _Form(form.r2, form.dims, min(form.ttl, part.ttl))
        return form
    if isinstance(metric, AnyOf):
        rest = [m for m in metric.metrics if not isinstance(m, HeldItem)]
        if len(rest) == 1 and len(metric.metrics) == 2:
            inner = soa_form(rest[0])
            if not inner.heldable:
                return _Form(inner.r2, inner.dims, inner.ttl, heldable=True)
        raise UnsupportedMetricError(f"any other than held_item or one conjunction: {metric!r}")
    raise UnsupportedMetricError(f"metric {metric.name!r}")


class Batched:
    """The batched prototype: every robot's objects in one structure of arrays.

    Rows are appended as objects are written (:meth:`add`, :meth:`write`),
    with their type's metric parameters copied in, so a pass is a handful of
    numpy operations over every row of every robot (:meth:`masks`).
    """

    def __init__(self, focus: FocusConfig, robots: int, capacity: int) -> None:
        self.focus = focus
        self.n = 0
        self.x = np.zeros(capacity)
        self.y = np.zeros(capacity)
        self.z = np.zeros(capacity)
        self.ts = np.zeros(capacity)
        self.owner = np.zeros(capacity, dtype=np.int64)
        self.r2 = np.zeros(capacity)
        self.z_weight = np.zeros(capacity)  # 1.0 where the radius is 3D
        self.ttl = np.zeros(capacity)
        self.heldable = np.zeros(capacity, dtype=np.bool_)
        self.held = np.zeros(capacity, dtype=np.bool_)
        self.ids: list[str] = []
        self.row: list[dict[str, int]] = [{} for _ in range(robots)]
        self.px = np.zeros(robots)
        self.py = np.zeros(robots)
        self.pz = np.zeros(robots)
        self.now = np.zeros(robots)
        self.old = np.zeros(capacity, dtype=np.bool_)
        self._forms: dict[str, _Form] = {}

    def form(self, type_name: str) -> _Form:
        f = self._forms.get(type_name)
        if f is None:
            f = self._forms[type_name] = soa_form(self.focus.metric_for(type_name))
        return f

    def add(self, owner: int, obj: WorldObject) -> None:
        r = self.n
        self.n += 1
        self.ids.append(obj.id)
        self.row[owner][obj.id] = r
        self.owner[r] = owner
        f = self.form(obj.type)
        self.ttl[r] = f.ttl
        self.heldable[r] = f.heldable
        self.z_weight[r] = 1.0 if f.dims == 3 else 0.0
        # An object located EVERYWHERE is never within a radius (mapfocus.model.space):
        # a negative squared radius says so without NaNs in the arithmetic.
        self.r2[r] = f.r2 if isinstance(obj.location, Point) or f.r2 == math.inf else -1.0
        self.write(owner, obj)

    def write(self, owner: int, obj: WorldObject) -> None:
        r = self.row[owner][obj.id]
        loc = obj.location
        if isinstance(loc, Point):
            self.x[r], self.y[r], self.z[r] = loc.x, loc.y, loc.z
        self.ts[r] = obj.timestamp

    def set_state(self, owner: int, state: RobotState) -> None:
        p = state.pose
        self.px[owner], self.py[owner], self.pz[owner] = p.x, p.y, p.z
        self.now[owner] = state.time
        rows = self.row[owner]
        self.held[[*rows.values()]] = False
        if state.held_item is not None and state.held_item in rows:
            self.held[rows[state.held_item]] = True

    def masks(self) -> tuple[BoolArray, IntArray]:
        """IsLocal for every row of every robot, and the rows that flipped since
        the last call: the whole pass of the prototype, timed by the benchmark."""
        n, own = self.n, self.owner[: self.n]
        # The same operations, in the same order, as Radius.mask and Ttl.mask,
        # so the answers agree bit for bit at the boundary.
        d2 = self.x[:n] - self.px[own]
        d2 *= d2
        dy = self.y[:n] - self.py[own]
        dy *= dy
        d2 += dy
        dz = self.z[:n] - self.pz[own]
        dz *= dz
        dz *= self.z_weight[:n]
        d2 += dz
        mask = d2 <= self.r2[:n]
        mask &= self.now[own] - self.ts[:n] <= self.ttl[:n]
        mask |= self.held[:n] & self.heldable[:n]
        flips = np.flatnonzero(mask ^ self.old[:n])
        self.old[:n] = mask
        return mask, flips

    def local_ids(self, mask: BoolArray) -> list[set[str]]:
        """The ids each robot's mask keeps (for the checks, not timed)."""
        out: list[set[str]] = [set() for _ in self.row]
        for r in np.flatnonzero(mask).tolist():
            out[int(self.owner[r])].add(self.ids[r])
        return out


class _Lookup:
    """The FocusContext of the reference: lookups in the robot's serial copy."""

    def __init__(self, snapshot: Mapping[str, WorldObject]) -> None:
        self.snapshot = snapshot

    def lookup(self, object_id: str) -> WorldObject | None:
        return self.snapshot.get(object_id)


def _is_local(focus: FocusConfig, state: RobotState,
              ctx: _Lookup) -> Callable[[WorldObject], bool]:
    def is_local(obj: WorldObject) -> bool:
        return focus.is_local(obj, state, ctx)

    return is_local


@dataclass
class Workload:
    """The team's data and the three implementations, kept in step by :meth:`advance`."""

    focus: FocusConfig
    rng: np.random.Generator
    states: list[RobotState]
    headings: list[float]
    modelers: list[WorldModeler]
    incremental: list[MapFocuser]
    full: list[MapFocuser]
    snapshots: list[dict[str, WorldObject]]
    reference: list[dict[str, WorldObject]]
    movable: list[list[str]]
    batched: Batched
    writer_s: float = 0.0
    checked: int = field(default=0)
    fast: list[MapFocuser] = field(default_factory=list)

    def advance(self) -> None:
        """One period: every robot moves and re-sights ``CHANGES`` objects (not timed
        but the World Modelers' writes, kept in ``writer_s``)."""
        t_write = 0.0
        for k, state in enumerate(self.states):
            h = self.headings[k] + float(self.rng.normal(0.0, 0.3))
            self.headings[k] = h
            p = state.pose
            state = state.moved_to(Point(p.x + STEP * math.cos(h), p.y + STEP * math.sin(h)),
                                   heading=h).advanced(state.time + PERIOD)
            self.states[k] = state
            snap, movable = self.snapshots[k], self.movable[k]
            ops = []
            picks = (self.rng.choice(len(movable), size=min(CHANGES, len(movable)),
                                     replace=False).tolist() if movable else [])
            for j in picks:
                old = snap[movable[j]]
                loc = old.location
                assert isinstance(loc, Point)
                jx, jy = self.rng.normal(0.0, 0.05, size=2).tolist()
                new = old.moved_to(Point(loc.x + jx, loc.y + jy), timestamp=state.time)
                snap[new.id] = new
                self.batched.write(k, new)
                ops.append(Upsert(new))
            t0 = time.perf_counter()
            self.modelers[k].apply(ops)
            t_write += time.perf_counter() - t0
            self.batched.set_state(k, state)
        self.writer_s = t_write

    def refocus_all(self) -> None:
        for f, s in zip(self.incremental, self.states, strict=True):
            f.refocus(s)

    def fast_all(self) -> None:
        for f, s in zip(self.fast, self.states, strict=True):
            f.refocus(s)

    def full_all(self) -> None:
        for f, s in zip(self.full, self.states, strict=True):
            f.full_pass(s)

    def reference_all(self) -> None:
        focus = self.focus
        for snap, fm, s in zip(self.snapshots, self.reference, self.states, strict=True):
            algorithm1(snap.values(), fm, _is_local(focus, s, _Lookup(snap)))

    def check(self, mask: BoolArray) -> None:
        """Assert that (a) incremental, (a) full, (b) and (c) keep the same objects."""
        batched = self.batched.local_ids(mask)
        for k in range(len(self.states)):
            inc = self.incremental[k].focused_map.ids()
            full = self.full[k].focused_map.ids()
            ref = set(self.reference[k])
            if self.fast and list(self.fast[k].focused_map) != list(
                    self.incremental[k].focused_map):
                raise AssertionError(f"robot {k}: the fast focused map differs from (a)'s")
            if not inc == full == ref == batched[k]:
                raise AssertionError(
                    f"robot {k}: focused maps differ: incremental-only "
                    f"{sorted(inc - batched[k])}, batched-only {sorted(batched[k] - inc)}, "
                    f"full^ref {sorted(full ^ ref)}")
            self.checked += 1


def _objects(n: int, centre: Point, rng: np.random.Generator,
             robots: int) -> list[WorldObject]:
    n_msg = max(2, n // 20)
    n_rob = n // 10
    n_item = max(0, n - 1 - n_msg - n_rob)
    half = ARENA / 2

    def spot() -> Point:
        dx, dy = rng.uniform(-half, half, size=2).tolist()
        return Point(centre.x + dx, centre.y + dy)

    objs = [WorldObject("home", "home", spot(), timestamp=0.0)]
    objs += [WorldObject(f"msg-{i}", "communication", EVERYWHERE,
                         {"sender": f"r{int(rng.integers(robots))}", "kind": "help"},
                         timestamp=_T0 - float(rng.uniform(0.0, 15.0)))
             for i in range(n_msg)]
    objs += [WorldObject(f"robot-{i}", "robot", spot(), timestamp=_T0 - float(rng.uniform(0, 2)))
             for i in range(n_rob)]
    objs += [WorldObject(f"item-{i}", "item", spot(), timestamp=_T0 - float(rng.uniform(0, 45)))
             for i in range(n_item)]
    return objs[:n]


def build(n: int, *, robots: int = ROBOTS, seed: int = 7,
          focus: FocusConfig | None = None) -> Workload:
    """The small-map workload at ``n`` objects per robot, first pass done."""
    cfg = focus if focus is not None else load_rules(FOCUS_RULES).focus
    types = load_rules(FOCUS_RULES).types
    rng = np.random.default_rng([seed, n, robots])
    batched = Batched(cfg, robots, robots * n)
    w = Workload(cfg, rng, [], [], [], [], [], [], [], [], batched)
    for k in range(robots):
        rid = f"r{k}"
        centre = Point(float(rng.uniform(0, 100)), float(rng.uniform(0, 100)))
        objs = _objects(n, centre, rng, robots)
        items = [o.id for o in objs if o.type == "item"]
        held = items[0] if items and rng.random() < 0.3 else None
        if held is not None:  # what a robot holds is where it is
            i = next(j for j, o in enumerate(objs) if o.id == held)
            objs[i] = objs[i].moved_to(centre)
        state = RobotState(rid, centre, heading=float(rng.uniform(-math.pi, math.pi)),
                           time=_T0, held_item=held)
        wm = WorldModeler(types=types)
        wm.apply(Insert(o) for o in objs)
        w.states.append(state)
        w.headings.append(state.heading)
        w.modelers.append(wm)
        w.incremental.append(MapFocuser(wm.view, cfg, state, name=f"focuser-{rid}"))
        w.full.append(MapFocuser(wm.view, cfg, state, incremental=False))
        w.fast.append(FastMapFocuser(wm.view, cfg, state, name=f"fast-{rid}"))
        w.snapshots.append({o.id: o for o in objs})
        w.reference.append({})
        w.movable.append([o.id for o in objs if o.type in ("item", "robot")])
        for o in objs:
            batched.add(k, o)
        batched.set_state(k, state)
    w.refocus_all()
    w.full_all()
    w.fast_all()
    w.reference_all()
    w.check(batched.masks()[0])
    return w


@dataclass
class SmallMapCase:
    """Figures at one map size; times are wall microseconds per robot-pass (medians)."""

    n_objects: int
    robots: int
    passes: int
    changes_per_pass: int
    focused_mean: float
    refocus_us: float  # (a) MapFocuser.refocus, what the team runs
    full_pass_us: float  # (a) MapFocuser.full_pass
    python_us: float  # (b) mapfocus.testing.algorithm1
    batched_us: float  # (c) the batched prototype's floor
    writer_us: float  # World Modeler applying the changes (not in the above)
    fast_us: float  # (d) FastMapFocuser.refocus
    refocus_vs_python: float
    full_vs_python: float
    refocus_vs_batched: float
    full_vs_batched: float
    masks_checked: int
    fast_vs_python: float = 0.0
    refocus_vs_fast: float = 0.0


@contextmanager
def _no_gc() -> Iterator[None]:
    # As timeit does: a collection landing inside a timed loop would be charged to it.
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        gc.enable()


def _case(n: int, *, robots: int, passes: int, seed: int) -> SmallMapCase:
    w = build(n, robots=robots, seed=seed)
    times: dict[str, list[float]] = {"inc": [], "full": [], "py": [], "soa": [], "wr": [],
                                     "fast": []}
    per = 1e6 / robots
    with _no_gc():
        for _ in range(passes):
            w.advance()
            times["wr"].append(w.writer_s)
            t0 = time.perf_counter()
            w.refocus_all()
            t1 = time.perf_counter()
            w.full_all()
            t2 = time.perf_counter()
            w.reference_all()
            t3 = time.perf_counter()
            mask, _ = w.batched.masks()
            t4 = time.perf_counter()
            w.fast_all()
            times["fast"].append(time.perf_counter() - t4)
            times["inc"].append(t1 - t0)
            times["full"].append(t2 - t1)
            times["py"].append(t3 - t2)
            times["soa"].append(t4 - t3)
            w.check(mask)
    med = {k: statistics.median(v) * per for k, v in times.items()}
    focused = statistics.fmean(len(f.focused_map) for f in w.incremental)
    return SmallMapCase(
        n_objects=n, robots=robots, passes=passes, changes_per_pass=CHANGES,
        focused_mean=focused, refocus_us=med["inc"], full_pass_us=med["full"],
        python_us=med["py"], batched_us=med["soa"], writer_us=med["wr"], fast_us=med["fast"],
        refocus_vs_python=med["inc"] / med["py"], full_vs_python=med["full"] / med["py"],
        refocus_vs_batched=med["inc"] / med["soa"], full_vs_batched=med["full"] / med["soa"],
        masks_checked=w.checked, fast_vs_python=med["fast"] / med["py"],
        refocus_vs_fast=med["inc"] / med["fast"])


def run(*, sizes: Sequence[int] = SIZES, robots: int = ROBOTS, passes: int = 40,
        seed: int = 7) -> list[SmallMapCase]:
    """Every size of the small-map workload, in one run."""
    return [_case(n, robots=robots, passes=passes, seed=seed) for n in sizes]


def report(cases: Sequence[SmallMapCase]) -> str:
    """The small-map table: us per robot-pass, and the ratios."""
    if not cases:
        return ""
    c0 = cases[0]
    lines = [
        f"small maps: {c0.robots} robots, each its own world model of N objects "
        f"(rules/focus.yaml metrics), {c0.passes} passes,",
        f"  a {STEP} m move and {c0.changes_per_pass} re-sighted objects per robot between "
        f"passes; wall us per robot-pass (median)",
        "       N  focused  (a) refocus  (a) full  (b) python  (c) batched"
        "   a-inc/b  a-full/b  a-inc/c  a-full/c   writer   (d) fast   d/b  a-inc/d",
    ]
    for c in cases:
        lines.append(
            f"  {c.n_objects:6d}  {c.focused_mean:7.1f}  {c.refocus_us:11.1f}"
            f"  {c.full_pass_us:8.1f}  {c.python_us:10.1f}  {c.batched_us:11.2f}"
            f"  {c.refocus_vs_python:8.2f}x {c.full_vs_python:8.2f}x"
            f" {c.refocus_vs_batched:7.0f}x {c.full_vs_batched:8.0f}x  {c.writer_us:6.1f}"
            f"  {c.fast_us:9.1f} {c.fast_vs_python:5.2f}x {c.refocus_vs_fast:7.1f}x")
    lines.append(
        "  (c) covers radius, ttl, everywhere/always, all, any(held_item, ...); not "
        "addressed_to_me, concerns_*, fov, behaviour_in, not, function metrics (so no "
        "intentions in the data), nor events or array upkeep. Masks of (a), (b), (c), "
        "and (d)'s focused map in order, asserted equal at every pass "
        f"({sum(c.masks_checked for c in cases)} robot-passes).")
    return "\n".join(lines)

