"""``mapfocus bench focus``: the Map Focuser against its baselines, in one run.

Data: ``M`` items at a density of 1 per m^2 (uniform in a square of side
sqrt(M)), plus 100 communications located EVERYWHERE; items use a euclidean
focus radius of 1.5 m (2D), communications the ``everywhere`` metric. The
robot stands at the centre.

Measured, each as the median of repeats:

1. a full Algorithm-1 pass at ``M = 100k`` (:meth:`MapFocuser.full_pass`),
   against (a) Algorithm 1 in plain Python over dicts, and (b) one numpy
   pass computing the distance mask over the same position arrays (the
   memory-bandwidth floor);
2. an incremental refocus after the robot moved 0.1 m and ``K = 100``
   objects changed, at ``M = 10k`` and ``M = 1M``: time per changed object
   and the 1M/10k ratio (the writer's cost of applying the K changes is
   reported separately: it is the World Modeler's, not the focuser's);
3. memory per object of the world model (and of the Map Focuser's own state)
   at ``M = 1M``, by tracemalloc;
4. the small-map workload a team runs (:mod:`mapfocus.bench.smallmaps`): 100
   robots, each refocusing its own world model of 20-200 objects with the
   shipped metrics, per robot-pass: the per-robot Map Focuser (incremental and
   full), the plain-Python reference, and the floor of a batched design (one
   numpy pass over every robot's objects), whose masks are asserted equal.
"""

from __future__ import annotations

import gc
import math
import statistics
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from mapfocus.bench import smallmaps
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.metrics import EverywhereMetric, Radius
from mapfocus.model.modeler import Insert, Upsert, WorldModeler
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldobject import WorldObject

__all__ = [
    "N_EVERYWHERE",
    "RADIUS",
    "FocusBenchResult",
    "bench_full_pass",
    "bench_memory",
    "bench_refocus",
    "report",
    "run",
]

RADIUS = 1.5
N_EVERYWHERE = 100


@dataclass
class FocusBenchResult:
    """All figures of one benchmark run (seconds unless named otherwise)."""

    m_full: int
    full_pass_s: float
    python_loop_s: float
    numpy_floor_s: float
    speedup_vs_python: float
    ratio_to_floor: float
    k_changed: int
    refocus_small_m: int
    refocus_small_s: float
    refocus_large_m: int
    refocus_large_s: float
    refocus_ratio_large_small: float
    refocus_us_per_change_small: float
    refocus_us_per_change_large: float
    writer_us_per_change_large: float
    focused_size_large: int
    memory_m: int
    world_model_bytes_per_object: float
    focuser_bytes_per_object: float
    #: One row per map size of the small-map workload (empty if not run).
    small_maps: list[smallmaps.SmallMapCase] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


class _NoGC:
    """Timing without the cyclic garbage collector, as :mod:`timeit` does: with a
    million live objects one collection costs more than what is measured."""

    def __enter__(self) -> None:
        gc.collect()
        gc.disable()

    def __exit__(self, *exc: object) -> None:
        gc.enable()


def _median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    with _NoGC():
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _items(m: int, rng: np.random.Generator) -> list[WorldObject]:
    side = math.sqrt(m)
    xy = rng.uniform(0.0, side, size=(m, 2))
    objs = [WorldObject(f"item-{i}", "item", Point(float(x), float(y)))
            for i, (x, y) in enumerate(xy.tolist())]
    objs += [WorldObject(f"msg-{i}", "communication", EVERYWHERE) for i in range(N_EVERYWHERE)]
    return objs


def _config() -> FocusConfig:
    return FocusConfig({"item": Radius(RADIUS, dims=2), "communication": EverywhereMetric()})


def _setup(m: int, seed: int) -> tuple[WorldModeler, MapFocuser, RobotState, list[WorldObject]]:
    rng = np.random.default_rng(seed)
    objs = _items(m, rng)
    wm = WorldModeler(history=max(1 << 16, len(objs) + 1))
    wm.apply(Insert(o) for o in objs)
    centre = math.sqrt(m) / 2
    state = RobotState("r1", Point(centre, centre))
    focuser = MapFocuser(wm.view, _config(), state)
    focuser.full_pass(state)
    return wm, focuser, state, objs


def bench_full_pass(m: int, *, seed: int, repeats: int) -> tuple[float, float, float]:
    """(mapfocus full pass, plain-Python Algorithm 1, numpy floor) in seconds."""
    _, focuser, state, objs = _setup(m, seed)
    full = _median_time(lambda: focuser.full_pass(state), repeats)

    dicts: list[dict[str, Any]] = [{"id": o.id, "type": o.type, "loc": o.location} for o in objs]
    px, py, r2 = state.pose.x, state.pose.y, RADIUS * RADIUS

    def is_local(d: dict[str, Any]) -> bool:
        if d["type"] == "communication":
            return True
        loc = d["loc"]
        dx, dy = loc.x - px, loc.y - py
        return bool(dx * dx + dy * dy <= r2)

    focused: dict[str, Any] = {}

    def python_algorithm1() -> None:
        # Algorithm 1 verbatim over a list of dicts: the baseline (a).
        for obj in dicts:
            oid = obj["id"]
            local = is_local(obj)
            if oid in focused and local:
                focused[oid] = obj
            elif oid in focused:
                del focused[oid]
            elif local:
                focused[oid] = obj

    python_loop = _median_time(python_algorithm1, max(3, repeats // 10))

    with focuser.world.reading() as model:
        table = next(t for t in model.tables() if t.type == "item")
        batch = table.batch()
    x, y = batch.x, batch.y
    floor = _median_time(lambda: np.flatnonzero((x - px) ** 2 + (y - py) ** 2 <= r2), repeats)
    return full, python_loop, floor


def bench_refocus(m: int, *, k: int, seed: int, repeats: int) -> tuple[float, float, int]:
    """(refocus seconds, writer seconds, focused size) for ``k`` changes and a 0.1 m move."""
    wm, focuser, state, objs = _setup(m, seed)
    rng = np.random.default_rng(seed + 1)
    items = objs[:m]
    refocus_times: list[float] = []
    write_times: list[float] = []
    with _NoGC():
        _refocus_reps(wm, focuser, state, items, rng, k, m, repeats, refocus_times, write_times)
    return (statistics.median(refocus_times), statistics.median(write_times),
            len(focuser.focused_map))


def _refocus_reps(wm: WorldModeler, focuser: MapFocuser, state: RobotState,
                  items: list[WorldObject], rng: np.random.Generator, k: int, m: int,
                  repeats: int, refocus_times: list[float], write_times: list[float]) -> None:
    for rep in range(repeats):
        picks = rng.choice(m, size=k, replace=False).tolist()
        jitter = rng.normal(0.0, 0.05, size=(k, 2)).tolist()
        ops = []
        for i, (jx, jy) in zip(picks, jitter, strict=True):
            old = items[i]
            loc = old.location
            assert isinstance(loc, Point)
            items[i] = old.moved_to(Point(loc.x + jx, loc.y + jy), timestamp=float(rep))
            ops.append(Upsert(items[i]))
        heading = 2 * math.pi * rep / repeats
        p = state.pose
        state = state.moved_to(Point(p.x + 0.1 * math.cos(heading), p.y + 0.1 * math.sin(heading)))
        t0 = time.perf_counter()
        wm.apply(ops)
        t1 = time.perf_counter()
        focuser.refocus(state)
        t2 = time.perf_counter()
        write_times.append(t1 - t0)
        refocus_times.append(t2 - t1)


def bench_memory(m: int, *, seed: int) -> tuple[float, float]:
    """Bytes per object of the world model, and of the focuser's serial copy."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, math.sqrt(m), size=(m, 2)).tolist()
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    wm = WorldModeler(history=1024)
    wm.apply(Insert(WorldObject(f"item-{i}", "item", Point(x, y))) for i, (x, y) in enumerate(xy))
    model_bytes = tracemalloc.get_traced_memory()[0] - base
    focuser = MapFocuser(wm.view, _config(), RobotState("r1"), incremental=True)
    focuser.full_pass()
    focuser_bytes = tracemalloc.get_traced_memory()[0] - base - model_bytes
    tracemalloc.stop()
    return model_bytes / m, focuser_bytes / m


def run(*, m_full: int = 100_000, m_small: int = 10_000, m_large: int = 1_000_000,
        k: int = 100, repeats: int = 30, seed: int = 7,
        memory_m: int | None = None, small_sizes: tuple[int, ...] = smallmaps.SIZES,
        small_robots: int = smallmaps.ROBOTS, small_passes: int = 40) -> FocusBenchResult:
    """Run every measurement and return the figures (``small_sizes=()`` skips the
    small-map workload)."""
    full, loop, floor = bench_full_pass(m_full, seed=seed, repeats=repeats)
    small, _, _ = bench_refocus(m_small, k=k, seed=seed, repeats=repeats)
    large, writer, fsize = bench_refocus(m_large, k=k, seed=seed, repeats=repeats)
    mem_model, mem_mirror = bench_memory(memory_m or m_large, seed=seed)
    small_maps = smallmaps.run(sizes=small_sizes, robots=small_robots, passes=small_passes,
                               seed=seed)
    return FocusBenchResult(
        m_full=m_full, full_pass_s=full, python_loop_s=loop, numpy_floor_s=floor,
        speedup_vs_python=loop / full, ratio_to_floor=full / floor, k_changed=k,
        refocus_small_m=m_small, refocus_small_s=small, refocus_large_m=m_large,
        refocus_large_s=large, refocus_ratio_large_small=large / small,
        refocus_us_per_change_small=small / k * 1e6, refocus_us_per_change_large=large / k * 1e6,
        writer_us_per_change_large=writer / k * 1e6, focused_size_large=fsize,
        memory_m=memory_m or m_large, world_model_bytes_per_object=mem_model,
        focuser_bytes_per_object=mem_mirror, small_maps=small_maps,
    )


def report(r: FocusBenchResult) -> str:
    """A readable table with the targets of the issue beside each figure."""
    # The targets are stated for these sizes; a --quick run only smokes.
    at_target = (r.m_full, r.refocus_small_m, r.refocus_large_m) == (100_000, 10_000, 1_000_000)

    def ok(flag: bool) -> str:
        if not at_target:
            return "not judged: smaller sizes than the target's"
        return "ok" if flag else "MISSED"

    lines = [
        f"full Algorithm-1 pass, M = {r.m_full:,} (+{N_EVERYWHERE} EveryWhere), radius {RADIUS} m",
        f"  mapfocus full pass        {r.full_pass_s * 1e3:9.3f} ms",
        f"  (a) plain-Python loop     {r.python_loop_s * 1e3:9.3f} ms"
        f"   speed-up {r.speedup_vs_python:7.1f}x"
        f"  (target >= 50x: {ok(r.speedup_vs_python >= 50)})",
        f"  (b) numpy floor           {r.numpy_floor_s * 1e3:9.3f} ms"
        f"   ratio    {r.ratio_to_floor:7.2f}x  (target <= 3x: {ok(r.ratio_to_floor <= 3)})",
        f"refocus after a 0.1 m move and K = {r.k_changed} changed objects",
        f"  M = {r.refocus_small_m:>9,}          {r.refocus_small_s * 1e6:9.1f} us"
        f"   {r.refocus_us_per_change_small:5.2f} us/change",
        f"  M = {r.refocus_large_m:>9,}          {r.refocus_large_s * 1e6:9.1f} us"
        f"   {r.refocus_us_per_change_large:5.2f} us/change"
        f"  (target <= 1 us: {ok(r.refocus_us_per_change_large <= 1.0)})",
        f"  ratio M=1M / M=10k        {r.refocus_ratio_large_small:9.2f}x"
        f"  (target <= 1.5x: {ok(r.refocus_ratio_large_small <= 1.5)})",
        f"  (World Modeler applying the K changes: {r.writer_us_per_change_large:.2f} us/change;"
        f" focused map: {r.focused_size_large} objects)",
        f"memory at M = {r.memory_m:,}",
        f"  world model               {r.world_model_bytes_per_object:9.0f} B/object",
        f"  Map Focuser state         {r.focuser_bytes_per_object:9.0f} B/object",
    ]
    if r.small_maps:
        lines.append(smallmaps.report(r.small_maps))
    return "\n".join(lines)
