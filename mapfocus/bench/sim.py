"""``mapfocus bench sim``: the whole simulation, where its wall time goes, and its floors.

Cases: the shipped foraging scenario (``scenarios/foraging.yaml``) with 4,
10, 100 and 1000 robots, focus on and off. Above 4 robots the scenario is
scaled (:func:`scaled`) so that the density stays the shipped one: the arena
side times ``sqrt(N / 4)``, ``N / 4 x 10`` items, the radio range 10 m; the
home area keeps its shipped size in its corner.

Each case runs a fixed simulated duration (:func:`default_duration`) through
the real pipeline, as :func:`~mapfocus.sim.run.run_scenario` does:
:class:`~mapfocus.sim.world.SimWorld`, ``Team.build(...,
options=TeamOptions.for_scenario(sc))``, ``team.step()`` and the very trace
records ``run_scenario`` writes, serialised and digested (no file written),
so that the case's ``trace_sha256`` is ``run_scenario``'s for the same
scenario and time limit: tracing is measured, and so is the proof that the
benchmark changed nothing.

Where the time goes: the methods of the *instances* of the run (never the
classes, never production code) are wrapped by a clock
(:class:`_Clocks`) that keeps each category's *exclusive* time (its own,
its wrapped callees' taken out):

* ``physics``: ``world.physics.step`` (pymunk and the layer around it);
* ``world``: the rest of ``world.step`` (drives and the task rules, carried
  items, the radio, GPS fixes);
* ``sensing``: every sensor's ``read`` and ``interpret`` (ray casting too);
* ``modeling``: the World Modeler's ``apply``;
* ``focusing``: the Map Focuser's ``step`` (its pass);
* ``scheduling``: the rest of each robot's ``runtime.run_until`` (the event
  queue, the world model snapshot handed to ``interpret``);
* ``deciding``: ``brain.decide`` (the Selector);
* ``ticking``: the rest of ``brain.tick`` (the tree engine, the ``always``
  protocols' pumps);
* ``leaves``: every leaf hook of every tree (``update``, and ``initialise``
  / ``terminate`` where a class has its own), as :mod:`mapfocus.bench.tick`
  times them;
* ``team``: the rest of ``team.step`` (its loops);
* ``tracing``: the rest of each step of the loop (the world snapshot, the
  decision records, :func:`~mapfocus.sim.trace.trace_line`, the digest).

The clock's own cost per wrapped call is measured first
(:meth:`_Clocks.calibrate`) and taken out of the category it falls in and
of the wall time; the report states how many calls were wrapped and what
they cost before that correction.

Floors, in the same run, on deep copies of the case's physics as the run
left it (the same bodies, in the same places, at the same speeds): raw
``pymunk.Space.step``; the project's :meth:`~mapfocus.sim.physics.Physics.step`;
``SimWorld.step`` with no minds; and the fast layer's :func:`pymunk.batch`
read and write alone (:meth:`~mapfocus.sim.physics.FastPhysics.exchange`),
what any layer that reads and writes the space once per step pays beyond
``Space.step``. And the leaf work per robot-tick times the
tick rate (the ticks the run took: the scenario's declared control rate):
what leaves alone cost per robot-second. Each floor is also shown as the
real-time factor it would bound the case to.

The target's budget: issue 12 asks 150x at 10 robots, 15x at 100 and 1.5x
at 1000 (:data:`TARGETS`), the same 667 us of wall time per robot-second
each. The report sets against it what no engine below the trees removes:
the trees (their engine and leaves) and the Selector, as the run took them
at the declared control rates, and raw pymunk on the run's bodies; what is
left of the budget for everything else (physics layer, world, sensing,
modeling, focusing, scheduling, tracing), how many times cheaper all of that
must become, and the real-time factor the case would reach if it were free.

Engines: each case runs on the fast engine (the default; instrumented as
above) and again, uninstrumented, on the reference engine (``--engine
reference``, the per-robot path the fast one is tested against): the
report puts their real-time factors side by side, with their ratio, and
says whether both gave one trace digest (they must), up to 100 robots
(:data:`REFERENCE_MAX`; the reference's all-pairs ray cast at 1000 robots
needs arrays of about 200 MB each).

Peak memory is the process's (``ru_maxrss``): cases run in order of size,
so each one's figure is the peak so far; the resident set at the end of the
case is shown beside it.

>>> r = run(robots=(2,), focus=(True,), durations={2: 0.5}, floor_steps=5)
>>> c = r.cases[0]
>>> c.trace_sha256 == c.reference_sha256
True
>>> c.robots, c.steps, round(sum(c.shares.values()), 6)
(2, 10, 1.0)
"""

from __future__ import annotations

import copy
import dataclasses
import math
import resource
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import py_trees

from mapfocus.bt.build import walk
from mapfocus.lang.scenario import SCALED_RADIO_RANGE as _SCALED_RADIO_RANGE
from mapfocus.lang.scenario import Scenario, load_scenario
from mapfocus.robot.team import Team, TeamOptions

# run_scenario's own trace records and serialisation: the case's digest is
# then comparable with a plain run's (the benchmark's proof of no change).
from mapfocus.sim.run import _header, _Loop, _Trace, frozen_heap, load_team_rules
from mapfocus.sim.world import SimWorld

__all__ = [
    "CATEGORIES",
    "REFERENCE_MAX",
    "ROBOTS",
    "SCALED_RADIO_RANGE",
    "SCENARIO",
    "TARGETS",
    "CaseResult",
    "SimBenchResult",
    "default_duration",
    "report",
    "run",
    "scaled",
]

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "foraging.yaml"
#: The team sizes of the full run (``--quick``: 4 and 10).
ROBOTS: tuple[int, ...] = (4, 10, 100, 1000)
#: The radio range (m) of the scaled scenarios (the shipped one reaches the whole arena).
SCALED_RADIO_RANGE = _SCALED_RADIO_RANGE
#: Where the wall time goes, in the report's order (see the module docstring).
CATEGORIES: tuple[str, ...] = ("physics", "world", "sensing", "modeling", "focusing",
                               "scheduling", "deciding", "ticking", "leaves", "team", "tracing")
#: The largest team the reference engine runs in the bench (see :func:`run`).
REFERENCE_MAX = 100
#: Issue 12's real-time factor targets by team size: each is the same budget,
#: about 667 us of wall time per robot-second (:attr:`CaseResult.budget`).
TARGETS: dict[int, float] = {10: 150.0, 100: 15.0, 1000: 1.5}
#: What every robot's mind costs whatever the rest of the design: the tree
#: (its engine and its leaves) and the Selector, at the declared control rates.
_MIND = ("ticking", "leaves", "deciding")
#: The leaf hooks a tick calls (update always; the others where a class has its own).
_HOOKS = ("update", "initialise", "terminate")


def scaled(scenario: Scenario, robots: int) -> Scenario:
    """``scenario`` with ``robots`` robots, at its density when ``robots`` > 4
    (the shipped team: ``scale_arena`` of
    :meth:`~mapfocus.lang.scenario.Scenario.with_overrides`, which sweeps use too).

    >>> sc = scaled(load_scenario(SCENARIO), 100)
    >>> sc.name, sc.arena.width, sc.items.count, sc.radio.range, sc.arena.home_size
    ('foraging-100', 50.0, 250, 10.0, 2.0)
    >>> scaled(load_scenario(SCENARIO), 4).radio.range is None
    True
    """
    sc = scenario.with_overrides(robots=robots, scale_arena=True)
    if robots <= 4:
        return sc
    # Named as the shipped scaled files are (scenarios/foraging-100.yaml): the
    # name is in the trace's header, so the case's digest is that file's run's.
    return dataclasses.replace(sc, name=f"{scenario.name}-{robots}")


def default_duration(robots: int) -> float:
    """Simulated seconds of a case: 30 s up to 33 robots; above, the time
    limits of the issue's acceptance runs of the shipped scaled scenarios
    (``mapfocus run scenarios/foraging-100.yaml --time-limit 120``, and 60 s
    at 1000), so that their real-time factors compare with the bench's.

    >>> [default_duration(n) for n in ROBOTS]
    [30.0, 30.0, 120.0, 60.0]
    """
    if robots <= 33:
        return 30.0
    return 120.0 if robots <= 333 else 60.0


# -- the clock -----------------------------------------------------------------------
class _Clocks:
    """Exclusive seconds per category of the wrapped calls, nested or not.

    Each wrapped call pushes a slot for its callees' time; on return its
    elapsed time less its callees' goes to its category, and its elapsed time
    plus the wrapper's cost outside its own window to its caller's slot.
    """

    def __init__(self, outside: float = 0.0, inside: float = 0.0) -> None:
        self.seconds: dict[str, float] = dict.fromkeys(CATEGORIES, 0.0)
        self.calls = 0
        #: Wrapped calls per category (ticks: the tree ticks the run took).
        self.counts: dict[str, int] = dict.fromkeys(CATEGORIES, 0)
        # The wrapper's own cost per call: outside the timed window (charged
        # to the caller) and inside it (charged to the callee's category).
        self.outside, self.inside = outside, inside
        self._stack: list[float] = [0.0]
        #: (instance, method name) of every wrapper, for :func:`_unwrap`.
        self.wrapped: list[tuple[object, str]] = []

    def wrap(self, category: str, method: Callable[..., Any]) -> Callable[..., Any]:
        seconds, stack, pc, counts = self.seconds, self._stack, time.perf_counter, self.counts
        clock = self

        def timed(*args: Any, **kwargs: Any) -> Any:
            stack.append(0.0)
            t0 = pc()
            try:
                return method(*args, **kwargs)
            finally:
                elapsed = pc() - t0
                seconds[category] += elapsed - stack.pop() - clock.inside
                stack[-1] += elapsed + clock.outside
                clock.calls += 1
                counts[category] += 1
        return timed

    @property
    def per_call(self) -> float:
        """What one wrapped call adds to the wall time."""
        return self.outside + self.inside

    @classmethod
    def calibrate(cls, samples: int = 50_000) -> _Clocks:
        """A clock whose per-call costs are measured on an empty function."""
        def nothing() -> None:
            return None

        pc = time.perf_counter
        t0 = pc()
        for _ in range(samples):
            nothing()
        bare = (pc() - t0) / samples
        probe = cls()
        timed = probe.wrap("team", nothing)
        t0 = pc()
        for _ in range(samples):
            timed()
        total = (pc() - t0) / samples
        window = probe.seconds["team"] / samples
        return cls(outside=max(0.0, total - window), inside=max(0.0, window - bare))


def _wrap(obj: object, name: str, clock: _Clocks, category: str) -> None:
    """Time ``obj.name`` on the instance (the class is left alone)."""
    setattr(obj, name, clock.wrap(category, getattr(obj, name)))
    clock.wrapped.append((obj, name))


def _unwrap(clock: _Clocks) -> None:
    """Take every wrapper off again: the class's methods show through. (A deep
    copy of a wrapped instance would keep wrappers bound to the original.)"""
    for obj, name in reversed(clock.wrapped):
        delattr(obj, name)
    clock.wrapped.clear()


def _instrument(team: Team[SimWorld], world: SimWorld, loop: _Loop, clock: _Clocks) -> None:
    """Wrap the methods of this run's instances that the categories name."""
    _wrap(world, "step", clock, "world")
    _wrap(world.physics, "step", clock, "physics")
    _wrap(team, "step", clock, "team")
    _wrap(loop, "step", clock, "tracing")
    base = py_trees.behaviour.Behaviour
    for rid, m in team.members.items():
        _wrap(m.runtime, "run_until", clock, "scheduling")
        for sensor in world.robot(rid).sensors():
            _wrap(sensor, "read", clock, "sensing")
            _wrap(sensor, "interpret", clock, "sensing")
        _wrap(m.modeler, "apply", clock, "modeling")
        _wrap(m.focuser, "step", clock, "focusing")
        _wrap(m.brain, "decide", clock, "deciding")
        _wrap(m.brain, "tick", clock, "ticking")
        for node in walk(m.brain.tree.root):
            if isinstance(node, py_trees.composites.Composite | py_trees.decorators.Decorator):
                continue
            for hook in _HOOKS:
                if hook == "update" or getattr(type(node), hook) is not getattr(base, hook):
                    _wrap(node, hook, clock, "leaves")


# -- results -------------------------------------------------------------------------
@dataclass
class CaseResult:
    """One case's figures (seconds are wall seconds, the clock's cost taken out)."""

    robots: int
    focus: bool
    arena_side: float
    items: int
    radio_range: float | None
    sim_s: float
    steps: int
    setup_s: float
    wall_s: float
    #: Exclusive wall seconds per category (:data:`CATEGORIES`) and their shares.
    seconds: dict[str, float]
    shares: dict[str, float]
    delivered_messages: int
    sent_messages: int
    peak_rss_mb: float
    rss_mb: float
    #: Floors, microseconds per physics step, on copies of the run's physics.
    raw_pymunk_us: float
    physics_layer_us: float
    world_step_us: float
    #: The fast layer's pymunk.batch read and write alone, us per step.
    batch_io_us: float
    floor_steps: int
    #: Physics and leaf work inside the run, us per step and per robot-tick.
    physics_in_run_us: float
    leaf_us_per_tick: float
    #: Tree ticks and Selector decisions the run took, all robots (the
    #: scenario's control rates: at most one each per robot-step).
    ticks: int
    decisions: int
    wrapped_calls: int
    wrapper_s: float
    trace_sha256: str
    delivered_items: int
    #: The same case on the reference engine (``--engine reference``), not
    #: instrumented: its wall seconds and trace digest (None: not run).
    reference_wall_s: float | None = None
    reference_sim_s: float | None = None
    reference_sha256: str | None = None

    @property
    def reference_factor(self) -> float:
        """The reference engine's real-time factor (nan: not run)."""
        if self.reference_wall_s is None or self.reference_sim_s is None:
            return math.nan
        return self.reference_sim_s / self.reference_wall_s

    @property
    def speedup(self) -> float:
        """Fast engine over reference engine, in real-time factor (nan: not run)."""
        return self.real_time_factor / self.reference_factor

    @property
    def real_time_factor(self) -> float:
        return self.sim_s / self.wall_s

    @property
    def robot_s_per_s(self) -> float:
        return self.robots * self.sim_s / self.wall_s

    @property
    def us_per_robot_s(self) -> float:
        return self.wall_s / (self.robots * self.sim_s) * 1e6

    @property
    def messages_per_robot_s(self) -> float:
        return self.delivered_messages / (self.robots * self.sim_s)

    @property
    def steps_per_s(self) -> float:
        """Physics steps (and ticks) per simulated second."""
        return self.steps / self.sim_s

    @property
    def layer_vs_raw(self) -> float:
        """The project's physics layer against raw pymunk, the same bodies."""
        return _ratio(self.physics_layer_us, self.raw_pymunk_us)

    @property
    def ticks_per_robot_s(self) -> float:
        """Tree ticks per robot per simulated second (the declared tick rate)."""
        return self.ticks / (self.robots * self.sim_s)

    @property
    def leaf_us_per_robot_s(self) -> float:
        """Leaf work per tick times the tick rate."""
        return self.leaf_us_per_tick * self.ticks_per_robot_s

    def per_robot_s(self, *categories: str) -> float:
        """Wall us per robot-second spent in ``categories`` (exclusive times)."""
        return sum(self.seconds[c] for c in categories) / (self.robots * self.sim_s) * 1e6

    @property
    def target(self) -> float:
        """The real-time factor :data:`TARGETS` asks of this team size (nan: none)."""
        return TARGETS.get(self.robots, math.nan)

    @property
    def budget(self) -> float:
        """Wall us per robot-second that the target allows (nan: no target)."""
        return 1e6 / (self.target * self.robots)

    @property
    def fixed_us_per_robot_s(self) -> float:
        """What no engine below the trees removes, per robot-second: the trees
        and the Selector as this run took them, and raw pymunk on its bodies."""
        return (self.per_robot_s(*_MIND)
                + self.raw_pymunk_us * self.steps_per_s / self.robots)

    @property
    def ceiling(self) -> float:
        """The real-time factor if everything but :attr:`fixed_us_per_robot_s` were free."""
        return _ratio(1e6, self.fixed_us_per_robot_s * self.robots)

    @property
    def rest_needed_cut(self) -> float:
        """How many times cheaper everything else must become to meet the
        target (inf: the fixed part alone exceeds the budget; nan: no target)."""
        left = self.budget - self.fixed_us_per_robot_s
        rest = self.us_per_robot_s - self.fixed_us_per_robot_s
        if not math.isfinite(left):
            return math.nan
        return _ratio(rest, left) if left > 0 else math.inf

    def bound(self, us_per_step: float) -> float:
        """The real-time factor a cost of ``us_per_step`` per step alone allows."""
        return _ratio(1e6, us_per_step * self.steps_per_s)

    @property
    def bounds(self) -> dict[str, float]:
        """Real-time factors each floor alone would allow."""
        return {"raw_pymunk": self.bound(self.raw_pymunk_us),
                "physics_layer": self.bound(self.physics_layer_us),
                "world_step": self.bound(self.world_step_us),
                "leaves": _ratio(1e6, self.leaf_us_per_robot_s * self.robots)}


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 else math.inf


@dataclass
class SimBenchResult:
    """Every case of one run."""

    scenario: str
    seed: int
    wrapper_outside_us: float
    wrapper_inside_us: float
    cases: list[CaseResult] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """Every figure, derived ones too, as JSON-ready data (an infinite ratio as None)."""
        data = asdict(self)
        for case, row in zip(self.cases, data["cases"], strict=True):
            for name in ("real_time_factor", "robot_s_per_s", "us_per_robot_s",
                         "messages_per_robot_s", "steps_per_s", "layer_vs_raw",
                         "leaf_us_per_robot_s", "ticks_per_robot_s", "reference_factor",
                         "speedup", "target", "budget", "fixed_us_per_robot_s", "ceiling",
                         "rest_needed_cut"):
                row[name] = _finite(getattr(case, name))
            row["bounds"] = {k: _finite(v) for k, v in case.bounds.items()}
        return data


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


# -- running -------------------------------------------------------------------------
def run(*, robots: Sequence[int] = ROBOTS, focus: Sequence[bool] = (True, False),
        durations: Mapping[int, float] | None = None, seed: int = 1,
        scenario: str | Path = SCENARIO, floor_steps: int = 100,
        reference: bool = True, reference_max: int = REFERENCE_MAX) -> SimBenchResult:
    """Run every case (``robots`` x ``focus``) for its duration (``durations``
    by team size, else :func:`default_duration`) on the fast engine, and
    measure its floors over ``floor_steps`` steps; with ``reference``, run it
    again on the reference engine (uninstrumented), for the side-by-side
    ratio and the proof that both give one trace (up to ``reference_max``
    robots: above it the reference's all-pairs ray cast alone needs about a
    gigabyte, and hours)."""
    base = load_scenario(scenario)
    base = dataclasses.replace(base, seed=seed)
    calibrated = _Clocks.calibrate()
    result = SimBenchResult(scenario=_shown(Path(scenario)), seed=seed,
                            wrapper_outside_us=calibrated.outside * 1e6,
                            wrapper_inside_us=calibrated.inside * 1e6)
    # Lean trees generate their code at their first tick, once per process:
    # an untimed two-robot warm-up keeps that out of the first case.
    _case(scaled(base, 2), 2 * base.dt, calibrated, 1)
    for n in robots:
        duration = (durations or {}).get(n, default_duration(n))
        for on in focus:
            sc = scaled(base, n).with_overrides(focus=on)
            case = _case(sc, duration, calibrated, floor_steps)
            if reference and n <= reference_max:
                case.reference_wall_s, case.reference_sim_s, case.reference_sha256 = \
                    _reference(sc, duration)
            result.cases.append(case)
    return result


def _build(sc: Scenario, engine: str, duration: float
           ) -> tuple[SimWorld, Team[SimWorld], _Loop, _Trace]:
    """The case's world, team, loop and trace, as ``run_scenario(sc,
    time_limit=duration)`` makes them (its header records the limit used)."""
    world = SimWorld(sc, engine=engine)
    team = Team.build(load_team_rules(sc), world, seed=sc.seed,
                      options=TeamOptions.for_scenario(sc, engine=engine))
    trace = _Trace(None)
    trace.write(_header(sc, world, duration))
    return world, team, _Loop(team, world, trace), trace


def _reference(sc: Scenario, duration: float) -> tuple[float, float, str]:
    """The case on the reference engine, as ``mapfocus run --engine reference``
    runs it: wall seconds, simulated seconds and the trace digest."""
    world, _team, loop, trace = _build(sc, "reference", duration)
    step = loop.step
    with frozen_heap():
        t0 = time.perf_counter()
        while not world.complete and world.now < duration - sc.dt * 1e-6:
            step()
        wall = time.perf_counter() - t0
    return wall, round(world.now, 9), trace.digest.hexdigest()


def _case(sc: Scenario, duration: float, calibrated: _Clocks, floor_steps: int) -> CaseResult:
    t0 = time.perf_counter()
    world, team, loop, trace = _build(sc, "fast", duration)
    clock = _Clocks(calibrated.outside, calibrated.inside)
    _instrument(team, world, loop, clock)
    setup = time.perf_counter() - t0
    step = loop.step
    with frozen_heap():  # as run_scenario runs it
        t0 = time.perf_counter()
        # run_scenario's loop condition, with the duration as the time limit.
        while not world.complete and world.now < duration - sc.dt * 1e-6:
            step()
        wall = time.perf_counter() - t0
    overhead = clock.calls * clock.per_call
    seconds = {k: max(0.0, v) for k, v in clock.seconds.items()}
    total = sum(seconds.values()) or 1.0
    rss = _rss_mb()
    _unwrap(clock)
    floors = _floors(world, floor_steps)
    ticks = clock.counts["ticking"]
    return CaseResult(
        robots=len(team.members), focus=sc.focus.enabled, arena_side=sc.arena.width,
        items=len(world.item_states()) + len(world.delivered), radio_range=sc.radio.range,
        sim_s=round(world.now, 9), steps=world.tick, setup_s=setup,
        wall_s=max(wall - overhead, 1e-9), seconds=seconds,
        shares={k: v / total for k, v in seconds.items()},
        delivered_messages=world.radio.deliveries, sent_messages=world.radio.sent,
        peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, rss_mb=rss,
        raw_pymunk_us=floors[0], physics_layer_us=floors[1], world_step_us=floors[2],
        batch_io_us=floors[3],
        floor_steps=floor_steps, physics_in_run_us=seconds["physics"] / max(world.tick, 1) * 1e6,
        leaf_us_per_tick=seconds["leaves"] / max(ticks, 1) * 1e6, ticks=ticks,
        decisions=clock.counts["deciding"],
        wrapped_calls=clock.calls, wrapper_s=overhead, trace_sha256=trace.digest.hexdigest(),
        delivered_items=len(world.delivered))


def _floors(world: SimWorld, steps: int) -> tuple[float, float, float, float]:
    """Microseconds per step of raw pymunk, of the physics layer, of the
    world with no minds, each on its own deep copy of the run's end state, and
    of the layer's batch read and write alone (nan: a layer without one)."""
    dt = world.dt
    space = copy.deepcopy(world.physics.space)
    raw = _per_step(lambda: space.step(dt), steps)
    physics = copy.deepcopy(world.physics)
    layer = _per_step(physics.step, steps)
    exchange = getattr(physics, "exchange", None)  # the fast layer's batch read and write
    io = _per_step(exchange, steps) if exchange is not None else math.nan
    alone = copy.deepcopy(world)
    whole = _per_step(alone.step, steps)
    return raw, layer, whole, io


def _per_step(step: Callable[[], None], steps: int) -> float:
    t0 = time.perf_counter()
    for _ in range(steps):
        step()
    return (time.perf_counter() - t0) / max(steps, 1) * 1e6


def _rss_mb() -> float:
    """The resident set now (MB), from /proc where there is one."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            pages = int(f.read().split()[1])
    except (OSError, IndexError, ValueError):
        return math.nan
    return pages * resource.getpagesize() / 2**20


def _shown(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(SCENARIO.parents[1]))
    except ValueError:
        return str(path)


# -- the report ----------------------------------------------------------------------
def _cut(cut: float) -> str:
    """A needed cut: "-" without a target, "over" when the fixed part alone
    is over the budget (no cut of the rest is enough)."""
    if math.isnan(cut):
        return "-"
    return "over" if math.isinf(cut) else f"{cut:.1f}x"


def _same(c: CaseResult) -> str:
    if c.reference_sha256 is None:
        return "-"
    return "yes" if c.reference_sha256 == c.trace_sha256 else "NO"


def report(r: SimBenchResult) -> str:
    """The cases side by side: speed, where the time goes, floors and bounds."""
    cases = r.cases
    head = [f"{c.robots} {'on' if c.focus else 'off'}" for c in cases]
    width = max([12, *(len(h) + 2 for h in head)])

    def row(label: str, values: Iterator[str] | list[str]) -> str:
        return f"  {label:<38}" + "".join(f"{v:>{width}}" for v in values)

    def num(v: float, fmt: str) -> str:
        return format(v, fmt) if math.isfinite(v) else "-"

    lines = [
        f"simulation of {r.scenario} (seed {r.seed}), one process; robots and focus per column;",
        "  above 4 robots: arena side x sqrt(N/4), N/4 x 10 items, radio range "
        f"{SCALED_RADIO_RANGE:g} m, home area as shipped",
        row("case (robots, focus)", head),
        row("arena side (m) / items", [f"{c.arena_side:.0f}/{c.items}" for c in cases]),
        row("simulated s (steps)", [f"{c.sim_s:g} ({c.steps})" for c in cases]),
        row("set-up s (world, team; untimed)", [f"{c.setup_s:.2f}" for c in cases]),
        row("wall s", [f"{c.wall_s:.2f}" for c in cases]),
        row("real-time factor (sim s / wall s)", [f"{c.real_time_factor:.3g}x" for c in cases]),
        row("robot-seconds per second", [f"{c.robot_s_per_s:.3g}" for c in cases]),
        row("wall us per robot-second", [f"{c.us_per_robot_s:,.0f}" for c in cases]),
        row("reference engine: real-time factor", [f"{num(c.reference_factor, '.3g')}x"
                                                   for c in cases]),
        row("fast / reference (real-time factor)", [f"{num(c.speedup, '.3g')}x"
                                                    for c in cases]),
        row("same trace on both engines", [_same(c) for c in cases]),
        row("ticks / decisions per robot-second",
            [f"{c.ticks_per_robot_s:.3g}/{c.decisions / (c.robots * c.sim_s):.3g}"
             for c in cases]),
        "  share of wall time:",
    ]
    for cat in CATEGORIES:
        lines.append(row(f"  {cat}", [f"{c.shares[cat]:.1%}" for c in cases]))
    lines += [
        row("messages delivered per robot-second", [f"{c.messages_per_robot_s:.2f}"
                                                    for c in cases]),
        row("peak RSS MB (process so far) / now", [f"{c.peak_rss_mb:.0f}/{num(c.rss_mb, '.0f')}"
                                                   for c in cases]),
        "  floors (us per step, same bodies: deep copies of the run's end state):",
        row("  raw pymunk Space.step", [f"{c.raw_pymunk_us:,.1f}" for c in cases]),
        row("  physics layer Physics.step", [f"{c.physics_layer_us:,.1f}" for c in cases]),
        row("  its pymunk.batch read + write alone", [num(c.batch_io_us, ",.1f")
                                                      for c in cases]),
        row("  SimWorld.step, no minds", [f"{c.world_step_us:,.1f}" for c in cases]),
        row("  physics in the run", [f"{c.physics_in_run_us:,.1f}" for c in cases]),
        row("  leaf work x tick rate (us/robot-s)",
            [f"{c.leaf_us_per_robot_s:,.0f}" for c in cases]),
        "  ratios:",
        row("  physics layer / raw pymunk", [f"{num(c.layer_vs_raw, '.1f')}x" for c in cases]),
        row("  (raw pymunk + batch I/O) / raw pymunk",
            [f"{num(_ratio(c.raw_pymunk_us + c.batch_io_us, c.raw_pymunk_us), '.1f')}x"
             for c in cases]),
        row("  world step / physics layer",
            [f"{num(_ratio(c.world_step_us, c.physics_layer_us), '.2f')}x" for c in cases]),
        row("  run / leaf work (per robot-second)",
            [f"{num(_ratio(c.us_per_robot_s, c.leaf_us_per_robot_s), '.1f')}x" for c in cases]),
        "  real-time factor each floor alone allows:",
    ]
    for name in ("raw_pymunk", "physics_layer", "world_step", "leaves"):
        lines.append(row(f"  {name.replace('_', ' ')}",
                         [f"{num(c.bounds[name], '.4g')}x" for c in cases]))
    lines += [
        "  the target's budget (issue 12: 150x at 10 robots, 15x at 100, 1.5x at 1000):",
        row("  target real-time factor", [f"{num(c.target, 'g')}x" for c in cases]),
        row("  budget, us per robot-second", [num(c.budget, ",.0f") for c in cases]),
        row("  trees + Selector (us/robot-s)", [f"{c.per_robot_s(*_MIND):,.0f}" for c in cases]),
        row("  + raw pymunk (us/robot-s)", [f"{c.fixed_us_per_robot_s:,.0f}" for c in cases]),
        row("  left of the budget for all else", [num(c.budget - c.fixed_us_per_robot_s,
                                                      ",.0f") for c in cases]),
        row("  all else now", [f"{c.us_per_robot_s - c.fixed_us_per_robot_s:,.0f}"
                                for c in cases]),
        row("  all else must get cheaper by", [_cut(c.rest_needed_cut) for c in cases]),
        row("  factor if all else were free", [f"{num(c.ceiling, '.4g')}x" for c in cases]),
    ]
    calls = ", ".join(f"{c.wrapped_calls / max(c.robots * c.steps, 1):.1f}" for c in cases)
    lines += [
        f"  note: wrapped calls per robot-step {calls}; each costs {r.wrapper_outside_us:.2f} + "
        f"{r.wrapper_inside_us:.2f} us (measured), taken out of the wall time and the shares "
        f"(before that: {max(c.wrapper_s / (c.wall_s + c.wrapper_s) for c in cases):.1%} "
        "of the wall time at most)",
        "  note: 'world' is SimWorld.step less physics (drives, task rules, radio, GPS); "
        "'scheduling' the runtimes' event queues (and the world-model snapshot each "
        "acquisition hands to interpret); 'ticking' the tree engine, 'leaves' its leaves; "
        "'tracing' run_scenario's trace records, serialised and digested",
        "  trace sha256 per case (the same as `mapfocus run` for that scenario and time limit): "
        + ", ".join(f"{h} {c.trace_sha256[:12]}" for h, c in zip(head, cases, strict=True)),
    ]
    return "\n".join(lines)
