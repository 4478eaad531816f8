"""``mapfocus bench tick``: the per-robot tick, lean classes against py_trees' own.

The tree is a deterministic 31-node behaviour selector (:func:`bench_spec`):
a root selector without memory over guarded sequences (flee, recharge,
deliver, collect, explore, idle) with a timeout, retries, inverters, a
repeat, a one-shot and a parallel. Its leaves are scripted: each returns a
cyclic pattern of statuses, started at a phase drawn from ``seed`` for each
robot, so that guards flip and higher priorities preempt running branches.
Each robot has its own tree, simulated clock (0.1 s per tick) and
blackboard namespace ``/robot<i>``; blackboard traffic is kept light (a
one-shot report) so that the figure is the tick machinery's.

For each robot count, three sets of the same trees are ticked round-robin
in the same run, each through :meth:`py_trees.trees.BehaviourTree.tick`:

* **lean**: :func:`~mapfocus.bt.build.build_tree` with ``lean=True``, in a
  tree prepared by :func:`mapfocus.bt.lean.attach` (no visitor, so the tick
  runs as compiled code without generators and skips BehaviourTree's walk);
* **stock**: ``lean=False``, py_trees' classes;
* **lean, plain tree**: lean classes in an un-attached BehaviourTree
  (the generator protocol is kept, as for a tree with visitors).

Times are medians of ``repeats``, with the cyclic garbage collector off as in
:mod:`timeit`. Afterwards every robot's tree must be in the same state in
the three sets, and for a few robots the tick-by-tick status traces of fresh
lean and stock trees are compared.

>>> r = run(robots=(2,), repeats=1, seed=1, ticks_per_size=40)
>>> r.nodes, r.traces_identical and r.states_identical
(31, True)
"""

from __future__ import annotations

import gc
import random
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import py_trees
from py_trees.common import Access, Status

from mapfocus.bt import lean as bt_lean
from mapfocus.bt.build import build_tree, count_ticks, status_line, status_trace
from mapfocus.bt.clock import SimClock
from mapfocus.bt.spec import Composite, Decorator, Leaf, Node, count_nodes

# Module constants: on Python 3.11 ``Status.SUCCESS`` (member access through the
# enum class) costs ~0.1 us, a module global a tenth of that.
S, F, R, INVALID = Status.SUCCESS, Status.FAILURE, Status.RUNNING, Status.INVALID
TICK_SECONDS = 0.1
#: Ticks of fresh trees compared status by status, for this many robots.
TRACE_TICKS, TRACE_ROBOTS = 120, 3

#: Each leaf's cyclic script.
SCRIPTS: dict[str, tuple[Status, ...]] = {
    "danger?": (F,) * 37 + (S,) * 3,
    "run away": (R,) * 4 + (S,),
    "battery low?": (F,) * 25 + (S,) * 8,
    "docked?": (F, F, F, S),
    "dock": (F, R, S),
    "carrying?": (F,) * 12 + (S,) * 10,
    "go home": (R,) * 6 + (S,),
    "obstacle?": (F,) * 9 + (S,),
    "drop": (S,),
    "item near?": (F,) * 5 + (S,) * 4,
    "catch": (F, R, R, S),
    "report": (R, S),
    "pick target": (S,),
    "wander": (R,),
    "scan": (S, R),
    "idle": (R,),
}


def bench_spec() -> Composite:
    """The benchmark's tree: priorities from flee (highest) to idle."""
    def leaf(name: str) -> Leaf:
        return Leaf(name, "condition" if name.endswith("?") else "action", name)

    def guarded(name: str, *children: Node, memory: bool = False) -> Composite:
        return Composite(name, "sequence", children=children, memory=memory)

    return Composite("behaviour", "selector", memory=False, children=(
        guarded("flee", leaf("danger?"),
                Decorator("flee 2s", "timeout", leaf("run away"), param=2.0)),
        guarded("recharge", leaf("battery low?"),
                Decorator("not docked", "inverter", leaf("docked?")),
                Decorator("dock x3", "retry", leaf("dock"), param=3)),
        guarded("deliver", leaf("carrying?"),
                Composite("move & watch", "parallel", policy="success_on_all",
                          synchronise=False, children=(
                              leaf("go home"),
                              Decorator("no obstacle", "inverter", leaf("obstacle?")))),
                leaf("drop")),
        guarded("collect", leaf("item near?"),
                Decorator("catch x3", "retry", leaf("catch"), param=3),
                Decorator("report once", "one_shot", leaf("report"))),
        guarded("explore", leaf("pick target"),
                Decorator("wander 1.5s", "timeout", leaf("wander"), param=1.5),
                Decorator("scan x2", "repeat", leaf("scan"), param=2), memory=True),
        leaf("idle"),
    ))


# -- scripted leaves, stock and lean ------------------------------------------


class _Script:
    """The scripted part of a leaf: a cyclic status pattern from a phase."""

    def _configure(self, script: tuple[Status, ...], phase: int,
                   report: py_trees.blackboard.Client | None) -> None:
        self.script, self.period, self.position = script, len(script), phase
        self.report = report
        self.interrupts = 0

    def update(self) -> Status:
        status = self.script[self.position % self.period]
        self.position += 1
        if self.report is not None and status is S:
            self.report.set("report", self.position)
        return status


class _Counting(_Script):
    """Counts preemptions (terminate RUNNING -> INVALID); untimed trees only,
    so that the timed leaves cost the same little in both builds."""

    status: Status

    def terminate(self, new_status: Status) -> None:
        if new_status is INVALID and self.status is R:
            self.interrupts += 1


class _StockLeaf(_Script, py_trees.behaviour.Behaviour):
    def __init__(self, name: str, script: tuple[Status, ...], phase: int,
                 report: py_trees.blackboard.Client | None) -> None:
        super().__init__(name)
        self._configure(script, phase, report)


class _LeanLeaf(_Script, bt_lean.LeanBehaviour):
    def __init__(self, name: str, script: tuple[Status, ...], phase: int,
                 report: py_trees.blackboard.Client | None) -> None:
        super().__init__(name)
        self._configure(script, phase, report)


class _CountingStockLeaf(_Counting, _StockLeaf):
    pass


class _CountingLeanLeaf(_Counting, _LeanLeaf):
    pass


_LEAF_CLASSES: dict[tuple[bool, bool], type[_StockLeaf] | type[_LeanLeaf]] = {
    (False, False): _StockLeaf, (True, False): _LeanLeaf,
    (False, True): _CountingStockLeaf, (True, True): _CountingLeanLeaf}


@dataclass
class _Robot:
    """One robot's tree in one build."""

    tree: py_trees.trees.BehaviourTree
    clock: SimClock
    leaves: list[_Script]

    def tick(self) -> None:
        self.clock.advance(TICK_SECONDS)
        self.tree.tick()


def _make_robot(robot: int, *, seed: int, lean: bool, attach: bool,
                counting: bool = False) -> _Robot:
    rng = random.Random(f"{seed}:{robot}")  # the same phases in every build
    bb = py_trees.blackboard.Client(name=f"robot{robot}:{'lean' if lean else 'stock'}",
                                    namespace=f"/robot{robot}")
    bb.register_key("report", access=Access.WRITE)
    leaf_class = _LEAF_CLASSES[lean, counting]
    leaves: list[_Script] = []

    def make_leaf(spec: Leaf) -> py_trees.behaviour.Behaviour:
        script = SCRIPTS[spec.key]
        node = leaf_class(spec.name, script, rng.randrange(len(script)),
                          bb if spec.key == "report" else None)
        leaves.append(node)
        return node

    clock = SimClock()
    root = build_tree(bench_spec(), make_leaf=make_leaf, clock=clock, lean=lean)
    tree = bt_lean.behaviour_tree(root) if attach else py_trees.trees.BehaviourTree(root)
    return _Robot(tree, clock, leaves)


# -- timing ---------------------------------------------------------------------


@dataclass
class SizeResult:
    """Figures for one robot count (microseconds per robot-tick)."""

    robots: int
    ticks_timed: int
    lean_us: float
    stock_us: float
    lean_plain_us: float
    ratio: float
    ratio_plain: float


@dataclass
class TickBenchResult:
    """All figures of one run."""

    nodes: int
    ticked_per_tick: float
    interrupts_per_tick: float
    sizes: list[SizeResult] = field(default_factory=list)
    traces_identical: bool = True
    states_identical: bool = True
    namespaces_separate: bool = True

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


class _NoGC:
    """Timing without the cyclic garbage collector, as :mod:`timeit` does."""

    def __enter__(self) -> None:
        gc.collect()
        gc.disable()

    def __exit__(self, *exc: object) -> None:
        gc.enable()


def _time_rounds(robots: list[_Robot], rounds: int) -> float:
    t0 = time.perf_counter()
    for _ in range(rounds):
        for robot in robots:
            robot.tick()
    return time.perf_counter() - t0


def _bench_size(n: int, *, repeats: int, seed: int, ticks: int,
                check: TickBenchResult) -> SizeResult:
    py_trees.blackboard.Blackboard.clear()
    builds = {name: [_make_robot(i, seed=seed, lean=lean, attach=attach) for i in range(n)]
              for name, lean, attach in (("lean", True, True), ("stock", False, False),
                                         ("plain", True, False))}
    rounds = max(2, -(-ticks // n))
    for robots in builds.values():  # warm-up round
        _time_rounds(robots, 1)
    times: dict[str, list[float]] = {name: [] for name in builds}
    with _NoGC():
        for rep in range(repeats):
            order = list(builds) if rep % 2 == 0 else list(reversed(builds))
            for name in order:
                times[name].append(_time_rounds(builds[name], rounds))
    per = {name: statistics.median(t) / (rounds * n) * 1e6 for name, t in times.items()}
    _check_states(builds, check)
    return SizeResult(n, rounds * n * repeats, per["lean"], per["stock"], per["plain"],
                      per["stock"] / per["lean"], per["stock"] / per["plain"])


def _check_states(builds: dict[str, list[_Robot]], check: TickBenchResult) -> None:
    """All builds were ticked alike: every robot's tree must be in one state."""
    lines = {name: [status_line(r.tree.root) for r in robots] for name, robots in builds.items()}
    check.states_identical &= lines["lean"] == lines["stock"] == lines["plain"]
    storage = py_trees.blackboard.Blackboard.storage
    check.namespaces_separate &= all(key.startswith("/robot") and key.count("/") == 2
                                     for key in storage)


def _trace_check(seed: int, check: TickBenchResult) -> None:
    """Fresh trees, tick by tick: statuses, interrupts and reach, lean vs stock."""
    for i in range(TRACE_ROBOTS):
        py_trees.blackboard.Blackboard.clear()
        lean, stock = (_make_robot(i, seed=seed, lean=x, attach=x, counting=True)
                       for x in (True, False))
        traces = [status_trace(r.tree.root, TRACE_TICKS, _advance(r.clock), tick=r.tree.tick)
                  for r in (lean, stock)]
        check.traces_identical &= traces[0] == traces[1]
    check.interrupts_per_tick = sum(leaf.interrupts for leaf in stock.leaves) / TRACE_TICKS
    fresh = _make_robot(0, seed=seed, lean=False, attach=False)
    reach = count_ticks(fresh.tree.root, TRACE_TICKS, _advance(fresh.clock))
    check.ticked_per_tick = sum(reach) / len(reach)


def _advance(clock: SimClock) -> Callable[[int], None]:
    return lambda _i: clock.advance(TICK_SECONDS)


def run(*, robots: Sequence[int] = (1, 100, 1000), repeats: int, seed: int,
        ticks_per_size: int = 3000) -> TickBenchResult:
    """Time the per-robot tick for each robot count (about ``ticks_per_size``
    robot-ticks per repeat and build)."""
    result = TickBenchResult(nodes=count_nodes(bench_spec()), ticked_per_tick=0.0,
                             interrupts_per_tick=0.0)
    _trace_check(seed, result)
    for n in robots:
        result.sizes.append(_bench_size(n, repeats=repeats, seed=seed, ticks=ticks_per_size,
                                        check=result))
    py_trees.blackboard.Blackboard.clear()
    return result


def report(r: TickBenchResult) -> str:
    """A readable table, with the target beside each ratio."""
    def verdict(ratio: float) -> str:
        return "ok" if ratio >= 10 else "MISSED"

    lines = [
        f"per-robot tick of a {r.nodes}-node behaviour selector "
        f"({r.ticked_per_tick:.1f} nodes ticked and {r.interrupts_per_tick:.2f} "
        "preemptions per tick), through BehaviourTree.tick()",
        "  robots    lean us   stock us    ratio (target >= 10x, aim 20x)"
        "    lean in a plain BehaviourTree",
    ]
    for s in r.sizes:
        lines.append(f"  {s.robots:>6}  {s.lean_us:9.2f}  {s.stock_us:9.2f}  {s.ratio:6.1f}x "
                     f"{verdict(s.ratio):>6}                  {s.lean_plain_us:9.2f} us "
                     f"{s.ratio_plain:5.1f}x")
    same = r.traces_identical and r.states_identical
    lines.append(f"  check: lean and stock status traces {'identical' if same else 'DIFFER'}"
                 f" ({TRACE_ROBOTS} robots x {TRACE_TICKS} ticks, and every robot's final"
                 " state in all three builds); blackboard namespaces "
                 f"{'separate' if r.namespaces_separate else 'MIXED'}")
    return "\n".join(lines)
