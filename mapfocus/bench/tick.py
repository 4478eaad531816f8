"""``mapfocus bench tick``: the per-robot tick, lean classes against py_trees' own.

Two sections, both lean against stock in the same run:

1. **engine**: a synthetic tree with scripted leaves, which isolates the tree
   machinery (below);
2. **compiled foraging trees**: the robots' own trees, compiled from
   ``rules/foraging.yaml`` with live leaves (see *Foraging* below).

The synthetic tree is a deterministic 31-node behaviour selector (:func:`bench_spec`):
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
  :class:`mapfocus.bt.lean.BehaviourTree` (no visitor, so the tick runs as
  compiled code without generators and skips BehaviourTree's walk);
* **stock**: ``lean=False``, py_trees' classes;
* **lean, plain tree**: lean classes in an un-attached BehaviourTree
  (the generator protocol is kept, as for a tree with visitors).

Times are medians of ``repeats``, with the cyclic garbage collector off as in
:mod:`timeit`. Afterwards every robot's tree must be in the same state in
the three sets, and for a few robots the tick-by-tick status traces of fresh
lean and stock trees are compared.

Foraging: for each robot count N, N robots' brains are compiled by
:func:`~mapfocus.robot.compiler.compile_robot` with ``lean=True`` and N more with
``lean=False``, each set in its own teams (:class:`~mapfocus.robot.team.Team`) over fresh
scripted worlds (:class:`~mapfocus.sim.kinematic.ScriptedWorld`) laid out alike
from ``seed`` (at most :data:`ROBOTS_PER_WORLD` robots a world, so that the
worlds' O(robots^2) sensing keeps 1000 robots affordable; robots and items
placed at random, :data:`AREA_PER_ROBOT` and :data:`ITEMS_PER_ROBOT` keeping
the density). Each step, untimed: every robot senses and focuses, the lean
brains decide and both builds get those decisions; then each build's trees
are ticked (``brain.tree.tick()``, timed, the cyclic garbage collector off,
the two builds in alternating order), every tree's per-node statuses (by walk
position) are compared with its twin's, and the worlds step. The first tick
is kept out of the figures (lean trees generate their compiled code then)
and reported apart.
Leaves (conditions over the focused map, the decision guard's blackboard
read, actions commanding the adapter) are the same py_trees behaviours in both
builds and are timed in both: their work dilutes the ratio. At the end the
worlds of the two builds must have identical traces.

>>> r = run(robots=(2,), repeats=1, seed=1, ticks_per_size=40, forage_max_steps=3)
>>> r.nodes, r.traces_identical and r.states_identical
(31, True)
>>> r.forage_nodes >= 30, r.forage_traces_identical and r.forage_worlds_identical
(True, True)
"""

from __future__ import annotations

import gc
import math
import random
import statistics
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Access, Status

from mapfocus.bt import lean as bt_lean
from mapfocus.bt.build import build_tree, count_ticks, status_line, status_trace, walk
from mapfocus.bt.clock import SimClock

# Module constants: on Python 3.11 ``Status.SUCCESS`` (member access through the
# enum class) costs ~0.1 us, a module global a tenth of that.
from mapfocus.bt.status import FAILURE as F
from mapfocus.bt.status import INVALID
from mapfocus.bt.status import RUNNING as R
from mapfocus.bt.status import SUCCESS as S
from mapfocus.lang.rules import RuleSet, load_rules
from mapfocus.lang.selector import Decision
from mapfocus.lang.treespec import Composite, Decorator, Leaf, Node, count_nodes
from mapfocus.robot.compiler import RobotBrain
from mapfocus.robot.team import Team, TeamOptions
from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

__all__ = [
    "AREA_PER_ROBOT",
    "FORAGE_MIN_STEPS",
    "FORAGING_RULES",
    "ITEMS_PER_ROBOT",
    "ROBOTS_PER_WORLD",
    "SCRIPTS",
    "TICK_SECONDS",
    "TRACE_ROBOTS",
    "TRACE_TICKS",
    "ForageSizeResult",
    "SizeResult",
    "TickBenchResult",
    "bench_spec",
    "report",
    "run",
]

TICK_SECONDS = 0.1
#: Ticks of fresh trees compared status by status, for this many robots.
TRACE_TICKS, TRACE_ROBOTS = 120, 3

#: The foraging section's rules (the shipped foraging Selector).
FORAGING_RULES = Path(__file__).resolve().parents[2] / "rules" / "foraging.yaml"
#: Robots of one scripted world (the worlds' sensing is O(robots^2) per step).
ROBOTS_PER_WORLD = 50
#: Arena area (m^2) and items per robot of a foraging world (arena sides >= 10 m).
AREA_PER_ROBOT, ITEMS_PER_ROBOT = 25.0, 2
#: Timed foraging ticks per robot are at least this (unless capped lower).
FORAGE_MIN_STEPS = 10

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
class ForageSizeResult:
    """Foraging figures for one robot count (microseconds per robot-tick of
    ``brain.tree.tick()``; the untimed first tick apart)."""

    robots: int
    worlds: int
    ticks_per_robot: int
    ticks_timed: int
    lean_us: float
    stock_us: float
    ratio: float
    lean_median_us: float
    stock_median_us: float
    lean_first_us: float
    stock_first_us: float
    decisions: dict[str, int] = field(default_factory=dict)
    traces_identical: bool = True
    worlds_identical: bool = True
    first_difference: str | None = None
    #: Leaf work per robot-tick (us) and leaf hook calls per robot-tick, from
    #: an instrumented lean twin run afterwards (:func:`_probe_leaves`).
    leaf_us: float = 0.0
    leaf_calls: float = 0.0
    #: Whether the twin's worlds ran exactly as the timed lean build's did.
    probe_identical: bool = True

    @property
    def ceiling(self) -> float:
        """The ratio a zero-cost lean engine would give: stock / leaf work."""
        return self.stock_us / self.leaf_us if self.leaf_us > 0 else math.inf

    @property
    def engine_ratio(self) -> float:
        """Stock against lean with the leaf work taken out of both."""
        lean = self.lean_us - self.leaf_us
        return (self.stock_us - self.leaf_us) / lean if lean > 0 else math.inf


@dataclass
class TickBenchResult:
    """All figures of one run: the synthetic section's, then the foraging
    section's (``forage_*``)."""

    nodes: int
    ticked_per_tick: float
    interrupts_per_tick: float
    sizes: list[SizeResult] = field(default_factory=list)
    traces_identical: bool = True
    states_identical: bool = True
    namespaces_separate: bool = True
    forage_rules: str = ""
    forage_nodes: int = 0
    forage_sizes: list[ForageSizeResult] = field(default_factory=list)
    forage_traces_identical: bool = True
    forage_worlds_identical: bool = True

    def to_json(self) -> dict[str, Any]:
        """Every figure, as JSON-ready plain data (an unbounded ratio as None)."""
        data = asdict(self)
        for size, row in zip(self.forage_sizes, data["forage_sizes"], strict=True):
            for name in ("ceiling", "engine_ratio"):
                value = getattr(size, name)
                row[name] = value if math.isfinite(value) else None
        return data


class _NoGC:
    """Timing without the cyclic garbage collector, as :mod:`timeit` does
    (``collect``: collect first, which costs a lot in a big process)."""

    def __init__(self, *, collect: bool = True) -> None:
        self.collect = collect

    def __enter__(self) -> None:
        if self.collect:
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


# -- the compiled foraging trees ------------------------------------------------


@dataclass
class _ForageBuild:
    """N robots' compiled brains (lean or stock) in their teams and worlds."""

    teams: list[Team[ScriptedWorld]]
    brains: list[RobotBrain]
    nodes: list[list[py_trees.behaviour.Behaviour]]  # each tree's nodes, in walk order

    def sense(self) -> None:
        """Every robot's sensors, World Modeler and Map Focuser up to now (as
        :meth:`Team.step` does before deciding)."""
        for team in self.teams:
            t = team.world.now
            for member in team.members.values():
                member.runtime.run_until(t + 1e-9)

    def commit(self, decisions: Sequence[Decision]) -> None:
        """Make ``decisions`` (one per robot, in order) the ones the trees run."""
        for brain, decision in zip(self.brains, decisions, strict=True):
            brain.commit(decision)

    def tick(self) -> float:
        """Tick every robot's tree once; the seconds it took (GC off)."""
        trees = [brain.tree for brain in self.brains]
        with _NoGC(collect=False):
            t0 = time.perf_counter()
            for tree in trees:
                tree.tick()
            return time.perf_counter() - t0

    def step_worlds(self) -> None:
        """Move every world on by one step."""
        for team in self.teams:
            team.world.step()


def _forage_worlds(n: int, seed: int) -> list[tuple[ScriptedWorld, int]]:
    """Fresh worlds for ``n`` robots, laid out by ``seed`` (the same every
    call), with each world's team seed. Robot ids are unique across worlds."""
    count = -(-n // ROBOTS_PER_WORLD)
    worlds: list[tuple[ScriptedWorld, int]] = []
    first = 0
    for w in range(count):
        size = n // count + (w < n % count)
        rng = np.random.default_rng([seed, n, w])
        side = max(10.0, math.sqrt(AREA_PER_ROBOT * size))
        robots = [RobotSpec(f"r{first + k:04d}", (float(x), float(y)), heading=float(h))
                  for k, (x, y, h) in enumerate(zip(rng.uniform(0, side, size),
                                                    rng.uniform(0, side, size),
                                                    rng.uniform(-math.pi, math.pi, size),
                                                    strict=True))]
        m = ITEMS_PER_ROBOT * size
        items = {f"i{first:04d}-{k:03d}": (float(x), float(y))
                 for k, (x, y) in enumerate(zip(rng.uniform(0, side, m),
                                                rng.uniform(0, side, m), strict=True))}
        team_seed = int(rng.integers(2**31))
        worlds.append((ScriptedWorld(arena=(side, side), items=items, robots=robots,
                                     seed=team_seed), team_seed))
        first += size
    return worlds


def _forage_build(rules: RuleSet, n: int, *, seed: int, lean: bool) -> _ForageBuild:
    """Compile ``rules`` for ``n`` robots on fresh worlds (lean or stock trees)."""
    teams = [Team.build(rules, world, seed=team_seed, options=TeamOptions(lean=lean))
             for world, team_seed in _forage_worlds(n, seed)]
    brains = [member.brain for team in teams for member in team.members.values()]
    return _ForageBuild(teams, brains, [list(walk(b.tree.root)) for b in brains])


def _forage_steps(n: int, *, ticks: int, max_steps: int) -> int:
    """Timed ticks per robot: about ``ticks`` robot-ticks, within bounds."""
    return max(1, min(max_steps, max(FORAGE_MIN_STEPS, -(-ticks // n))))


def _bench_forage(rules: RuleSet, n: int, *, seed: int,
                  steps: int) -> tuple[ForageSizeResult, int]:
    """Lean and stock foraging trees of ``n`` robots, side by side for
    ``steps`` timed ticks (after one untimed); the figures and the nodes of
    one tree."""
    py_trees.blackboard.Blackboard.clear()
    # Both builds use the same robot ids, hence the same /<id>/decision key:
    # each build commits the (common) decisions right before its own ticks.
    builds = {"lean": _forage_build(rules, n, seed=seed, lean=True),
              "stock": _forage_build(rules, n, seed=seed, lean=False)}
    lean, stock = builds["lean"], builds["stock"]
    names = [[node.name for node in nodes] for nodes in lean.nodes]
    same_trees = names == [[node.name for node in nodes] for nodes in stock.nodes]
    times: dict[str, list[float]] = {name: [] for name in builds}
    first: dict[str, float] = {}
    decided: Counter[str] = Counter()
    difference: str | None = None if same_trees else "the two builds' trees differ in shape"
    gc.collect()
    for step in range(steps + 1):
        for build in builds.values():
            build.sense()
        decisions = [brain.decide() for brain in lean.brains]
        decided.update(d.key for d in decisions)
        for name in (builds if step % 2 == 0 else reversed(builds)):
            builds[name].commit(decisions)
            elapsed = builds[name].tick()
            if step == 0:
                first[name] = elapsed
            else:
                times[name].append(elapsed)
        if difference is None:
            difference = _first_difference(lean, stock, step)
        for build in builds.values():
            build.step_worlds()
    worlds_identical = all(a.world.trace_sha256() == b.world.trace_sha256()
                           for a, b in zip(lean.teams, stock.teams, strict=True))
    lean_traces = [team.world.trace_sha256() for team in lean.teams]
    worlds = len(lean.teams)
    del lean, stock, builds  # the twin runs alone
    leaf_us, leaf_calls, probe_identical = _probe_leaves(rules, n, seed=seed, steps=steps,
                                                         traces=lean_traces)
    us = {name: sum(t) / (steps * n) * 1e6 for name, t in times.items()}
    median = {name: statistics.median(t) / n * 1e6 for name, t in times.items()}
    return ForageSizeResult(
        robots=n, worlds=worlds, ticks_per_robot=steps, ticks_timed=steps * n,
        lean_us=us["lean"], stock_us=us["stock"], ratio=us["stock"] / us["lean"],
        lean_median_us=median["lean"], stock_median_us=median["stock"],
        lean_first_us=first["lean"] / n * 1e6, stock_first_us=first["stock"] / n * 1e6,
        decisions=dict(sorted(decided.items())), traces_identical=difference is None,
        worlds_identical=worlds_identical, first_difference=difference, leaf_us=leaf_us,
        leaf_calls=leaf_calls, probe_identical=probe_identical), len(names[0])


#: The hooks of a leaf that its tick calls (update always; the others where
#: its class has more than py_trees' empty defaults).
_HOOKS = ("update", "initialise", "terminate")


class _LeafClock:
    """Seconds spent in the leaf hooks it wraps, and how many calls."""

    def __init__(self) -> None:
        self.seconds, self.calls = 0.0, 0

    def wrap(self, method: Callable[..., Any]) -> Callable[..., Any]:
        clock, pc = self, time.perf_counter

        def timed(*args: Any) -> Any:
            t0 = pc()
            try:
                return method(*args)
            finally:
                clock.seconds += pc() - t0
                clock.calls += 1
        return timed

    @staticmethod
    def overhead(samples: int = 20_000) -> float:
        """What one wrapped call adds to ``seconds`` with nothing inside (the
        clock's own cost, subtracted from the figures)."""
        probe = _LeafClock()
        nothing = probe.wrap(lambda: None)
        for _ in range(samples):
            nothing()
        return probe.seconds / samples


def _instrument(build: _ForageBuild) -> _LeafClock:
    """Time every leaf hook of ``build``'s trees (wrapped on the instances,
    which generated code and py_trees both call through)."""
    clock = _LeafClock()
    base = py_trees.behaviour.Behaviour
    for nodes in build.nodes:
        for node in nodes:
            if isinstance(node, py_trees.composites.Composite | py_trees.decorators.Decorator):
                continue
            for hook in _HOOKS:
                if hook == "update" or getattr(type(node), hook) is not getattr(base, hook):
                    setattr(node, hook, clock.wrap(getattr(node, hook)))
    return clock


def _probe_leaves(rules: RuleSet, n: int, *, seed: int, steps: int,
                  traces: list[str]) -> tuple[float, float, bool]:
    """Leaf work per robot-tick (us, the clock's overhead taken out), leaf
    calls per robot-tick, and whether the worlds' ``traces`` came out again.

    A twin of the timed lean build, laid out by the same seed and driven by
    its own (identical) decisions, with every leaf hook timed: the leaves do
    the work they did in the timed run, and the same work in both builds.
    """
    py_trees.blackboard.Blackboard.clear()
    twin = _forage_build(rules, n, seed=seed, lean=True)
    clock = _instrument(twin)
    per_call = _LeafClock.overhead()
    seconds, calls = 0.0, 0
    for step in range(steps + 1):
        twin.sense()
        twin.commit([brain.decide() for brain in twin.brains])
        before, before_calls = clock.seconds, clock.calls
        twin.tick()
        if step > 0:
            seconds += clock.seconds - before
            calls += clock.calls - before_calls
        twin.step_worlds()
    same = [team.world.trace_sha256() for team in twin.teams] == traces
    py_trees.blackboard.Blackboard.clear()
    ticks = steps * n
    return max(0.0, seconds - calls * per_call) / ticks * 1e6, calls / ticks, same


def _first_difference(lean: _ForageBuild, stock: _ForageBuild, step: int) -> str | None:
    """The first robot whose trees' per-node statuses differ after this tick."""
    for brain, a, b in zip(lean.brains, lean.nodes, stock.nodes, strict=True):
        if [node.status for node in a] != [node.status for node in b]:
            return (f"{brain.robot_id}, tick {step}: lean {status_line(a[0])!r} "
                    f"vs stock {status_line(b[0])!r}")
    return None


def run(*, robots: Sequence[int] = (1, 100, 1000), repeats: int, seed: int,
        ticks_per_size: int = 3000, forage_ticks: int = 30_000, forage_max_steps: int = 400,
        rules: str | Path = FORAGING_RULES) -> TickBenchResult:
    """Time the per-robot tick for each robot count, in both sections.

    Synthetic: about ``ticks_per_size`` robot-ticks per repeat and build,
    medians of ``repeats``. Foraging (``rules``): every tick of one run is
    timed once (trees and worlds move on, so a tick cannot be repeated):
    about ``forage_ticks`` robot-ticks per build, between
    :data:`FORAGE_MIN_STEPS` and ``forage_max_steps`` ticks per robot.
    """
    result = TickBenchResult(nodes=count_nodes(bench_spec()), ticked_per_tick=0.0,
                             interrupts_per_tick=0.0)
    _trace_check(seed, result)
    for n in robots:
        result.sizes.append(_bench_size(n, repeats=repeats, seed=seed, ticks=ticks_per_size,
                                        check=result))
    py_trees.blackboard.Blackboard.clear()
    ruleset = load_rules(rules)
    result.forage_rules = _shown_path(Path(rules))
    for n in robots:
        steps = _forage_steps(n, ticks=forage_ticks, max_steps=forage_max_steps)
        size, result.forage_nodes = _bench_forage(ruleset, n, seed=seed, steps=steps)
        result.forage_sizes.append(size)
        result.forage_traces_identical &= size.traces_identical
        result.forage_worlds_identical &= size.worlds_identical
    return result


def _shown_path(path: Path) -> str:
    """``path`` relative to the project when inside it."""
    try:
        return str(path.resolve().relative_to(FORAGING_RULES.parents[1]))
    except ValueError:
        return str(path)


def report(r: TickBenchResult) -> str:
    """A readable report of both sections, with the target beside each ratio."""
    return "\n".join([*_report_engine(r), *_report_forage(r)])


def _verdict(ratio: float) -> str:
    """The issue's target: at least 10x faster than stock py_trees."""
    return "ok" if ratio >= 10 else "MISSED"


def _report_engine(r: TickBenchResult) -> list[str]:
    """The synthetic section: the tree engine alone."""
    lines = [
        "[1] engine: synthetic tree with scripted leaves (isolates the tree machinery)",
        f"per-robot tick of a {r.nodes}-node behaviour selector "
        f"({r.ticked_per_tick:.1f} nodes ticked and {r.interrupts_per_tick:.2f} "
        "preemptions per tick), through BehaviourTree.tick()",
        "  robots    lean us   stock us    ratio (target >= 10x, aim 20x)"
        "    lean in a plain BehaviourTree",
    ]
    for s in r.sizes:
        lines.append(f"  {s.robots:>6}  {s.lean_us:9.2f}  {s.stock_us:9.2f}  {s.ratio:6.1f}x "
                     f"{_verdict(s.ratio):>6}                  {s.lean_plain_us:9.2f} us "
                     f"{s.ratio_plain:5.1f}x")
    same = r.traces_identical and r.states_identical
    lines.append(f"  check: lean and stock status traces {'identical' if same else 'DIFFER'}"
                 f" ({TRACE_ROBOTS} robots x {TRACE_TICKS} ticks, and every robot's final"
                 " state in all three builds); blackboard namespaces "
                 f"{'separate' if r.namespaces_separate else 'MIXED'}")
    return lines


def _report_forage(r: TickBenchResult) -> list[str]:
    """The foraging section: the compiled robots' trees, live leaves included."""
    if not r.forage_sizes:
        return []
    lines = [
        "",
        f"[2] compiled foraging trees: {r.forage_rules}, {r.forage_nodes} nodes per robot, "
        "compile_robot(lean=True) vs compile_robot(lean=False)",
        "per-robot tick of brain.tree.tick() on scripted worlds laid out alike by the seed "
        f"(<= {ROBOTS_PER_WORLD} robots a world); sensing, decisions and world steps untimed, "
        "both builds run the lean brains' decisions",
        "  robots  worlds  ticks/robot    lean us   stock us    ratio (target >= 10x)"
        "    median lean/stock us   first tick lean/stock us",
    ]
    for s in r.forage_sizes:
        lines.append(f"  {s.robots:>6}  {s.worlds:>6}  {s.ticks_per_robot:>11}  "
                     f"{s.lean_us:9.2f}  {s.stock_us:9.2f}  {s.ratio:6.2f}x "
                     f"{_verdict(s.ratio):>6}       {s.lean_median_us:8.2f} /"
                     f"{s.stock_median_us:8.2f}"
                     f"     {s.lean_first_us:8.1f} /{s.stock_first_us:7.1f}")
    lines.append("  leaf work, the same in both builds (every leaf hook timed in an instrumented "
                 "lean twin run alone afterwards, its clock's cost taken out):")
    lines.append("  robots    leaf us  calls/tick    zero-cost-engine bound (stock / leaf)"
                 "    engine only ((stock - leaf) / (lean - leaf))")
    for s in r.forage_sizes:
        twin = "" if s.probe_identical else "   (the twin's worlds DIFFER: figures unreliable)"
        lines.append(f"  {s.robots:>6}  {s.leaf_us:9.2f}  {s.leaf_calls:10.2f}    "
                     f"{_times(s.ceiling):>36}    {_times(s.engine_ratio):>44}{twin}")
    for s in r.forage_sizes:
        total = sum(s.decisions.values()) or 1
        shares = ", ".join(f"{key} {count / total:.0%}" for key, count in s.decisions.items())
        lines.append(f"  decisions at {s.robots} robots (robot-ticks): {shares}")
    ticks = ", ".join(f"{s.robots} x {s.ticks_per_robot + 1}" for s in r.forage_sizes)
    lines.append(
        f"  check: lean and stock per-node statuses after every tick "
        f"{'identical' if r.forage_traces_identical else 'DIFFER'} (robots x ticks: {ticks}); "
        f"worlds' traces {'identical' if r.forage_worlds_identical else 'DIFFER'}")
    lines += [f"    first difference at {s.robots} robots: {s.first_difference}"
              for s in r.forage_sizes if s.first_difference]
    steps = sorted({s.ticks_per_robot for s in r.forage_sizes})
    if len(steps) > 1:
        fewest = min(r.forage_sizes, key=lambda s: s.ticks_per_robot)
        lines.append(f"  note: {fewest.ticks_per_robot} timed ticks per robot at "
                     f"{fewest.robots} robots (up to {steps[-1]} at fewer robots), to keep the "
                     "run short; figures are means over all timed ticks, the first tick apart")
    lines.append(
        "  note: leaf work (conditions over the focused map, the decision guard's read of the "
        "decision, actions reading the map and commanding the adapter, the handshake and the "
        "game) is the same py_trees behaviours in both builds and is timed in both: it dilutes "
        "the ratio, which is what it is; no engine, however lean, gets past the bound; "
        "section [1] isolates the engine")
    return lines


def _times(ratio: float) -> str:
    return f"{ratio:.2f}x" if math.isfinite(ratio) else "unbounded"
