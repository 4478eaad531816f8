"""A team of robots, each with its own World Modeler, Map Focuser and compiled brain.

This is the glue of the architecture for one robot, repeated per robot:
sensors -> World Modeler -> world model -> Map Focuser -> focused map ->
Selector -> behaviour tree -> adapter. :class:`Team` builds it over any
:class:`~mapfocus.model.world.World` whose robots are
:class:`~mapfocus.robot.adapter.RobotAdapter` s -- the scripted kinematic
backend and the pymunk simulator are two -- and steps every robot together
on the world's clock.

Each robot's sensors and Map Focuser run on a runtime that
``runtime_factory`` makes:

* :func:`simulated_runtime` (the default): the deterministic
  :class:`~mapfocus.runtime.simulated.SimulatedRuntime`, in lockstep with the
  world on simulated time -- every trace is reproducible bit for bit;
* :func:`threaded_runtime`: the :class:`~mapfocus.runtime.threaded.ThreadedRuntime`
  a real robot runs, one thread per sensor and one for the Map Focuser, on
  the wall clock; each team step waits until the wall clock has caught up
  with the world's (:class:`WallClockRuntime`). The Selector and the
  behaviour tree still tick in the caller's thread, once per step, and runs
  are no longer reproducible. Stop the threads with :meth:`Team.close` (or
  use the team as a context manager).

What is true of "real robots plug in the same way": the team, the brains,
the World Modeler and the Map Focuser run unchanged on the threaded runtime,
which the tests show over the kinematic backend (whose sensors tolerate
reading the world while it steps). A real robot needs its own
:class:`~mapfocus.robot.adapter.RobotAdapter` (hardware behind the same
methods) and a :class:`~mapfocus.model.world.World` that holds it (whose
``step`` only keeps the clock); neither ships with mapfocus.

>>> from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld
>>> from mapfocus.lang.rules import load_rules
>>> world = ScriptedWorld(items={"i0": (3, 3)}, robots=[RobotSpec("r0", (5, 5)),
...                                                   RobotSpec("r1", (6, 5))], seed=1)
>>> team = Team.build(load_rules("rules/foraging.yaml"), world, seed=1,
...                   options=TeamOptions(focuser_period=0.1))
>>> team.run(20)
>>> sorted(team.brains), team.members["r0"].focuser.period
(['r0', 'r1'], 0.1)
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from types import TracebackType
from typing import TYPE_CHECKING, Generic, Protocol, TypeAlias, TypeVar, runtime_checkable

import numpy as np

from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.small import FastMapFocuser
from mapfocus.lang.compute import DEFAULT_COSTS, ComputeCosts, Work
from mapfocus.lang.plugins import Plugins
from mapfocus.lang.rules import RuleSet
from mapfocus.lang.scenario import ControlSpec
from mapfocus.lang.selector import Decision
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.modeler import SensorProcessor, WorldModeler
from mapfocus.model.world import World
from mapfocus.robot.actions import RobotContext
from mapfocus.robot.adapter import RobotAdapter
from mapfocus.robot.avoidance import AvoidingAdapter
from mapfocus.robot.compiler import RobotBrain, compile_robot
from mapfocus.robot.compute import MeteredFocuser, Processor, metered_sensors
from mapfocus.runtime import PeriodicEntity
from mapfocus.runtime.fast import FastRuntime
from mapfocus.runtime.simulated import SimulatedRuntime
from mapfocus.runtime.threaded import ThreadedRuntime

if TYPE_CHECKING:
    from mapfocus.lang.scenario import Scenario

__all__ = [
    "ENGINES",
    "Avoidance",
    "FaultHooks",
    "Member",
    "MemberRuntime",
    "RuntimeFactory",
    "Team",
    "TeamOptions",
    "WallClockRuntime",
    "check_engine",
    "fast_runtime",
    "simulated_runtime",
    "threaded_runtime",
]


# -- runtimes ------------------------------------------------------------------------------
class MemberRuntime(Protocol):
    """What a team needs of a robot's runtime: run it until its clock reads ``t_end``."""

    def run_until(self, t_end: float) -> None:
        """Let the sensors and the Map Focuser run until ``t_end`` (s)."""
        ...


@runtime_checkable
class _Stoppable(Protocol):
    def stop(self) -> None: ...


#: ``factory(modeler, sensors, entities)``: the runtime of one robot, whose
#: sensors write ``modeler`` and whose ``entities`` (its Map Focuser) read it.
RuntimeFactory: TypeAlias = Callable[
    [WorldModeler, Sequence[SensorProcessor], Sequence[PeriodicEntity]], MemberRuntime]


def simulated_runtime(modeler: WorldModeler, sensors: Sequence[SensorProcessor],
                      entities: Sequence[PeriodicEntity]) -> SimulatedRuntime:
    """The deterministic runtime on simulated time (no event trace kept): the
    reference engine's."""
    return SimulatedRuntime(modeler, sensors, entities, record=False)


def fast_runtime(modeler: WorldModeler, sensors: Sequence[SensorProcessor],
                 entities: Sequence[PeriodicEntity]) -> FastRuntime:
    """:func:`simulated_runtime`'s events in its order, for less: the fast engine's
    (:class:`~mapfocus.runtime.fast.FastRuntime`)."""
    return FastRuntime(modeler, sensors, entities, record=False)


class WallClockRuntime:
    """A :class:`~mapfocus.runtime.threaded.ThreadedRuntime` paced by a team's steps.

    The first :meth:`run_until` starts the threads, and the runtime's clock
    (wall-clock seconds since then) is taken to read that first call's time;
    every call then waits until the clock reads ``t_end``. The threads run
    all along, so a step that takes long is not made up for: the world's
    clock and the runtime's agree to within one step plus the time a step
    takes. A fault in a thread is raised by the next :meth:`run_until` (or
    by :meth:`stop`).
    """

    def __init__(self, modeler: WorldModeler, sensors: Sequence[SensorProcessor],
                 entities: Sequence[PeriodicEntity]) -> None:
        self.threads = ThreadedRuntime(modeler, sensors, entities)
        self._origin: float | None = None  # the team's time when the threads started

    def run_until(self, t_end: float) -> None:
        if self._origin is None:
            self._origin = t_end
            self.threads.start()
        while (delay := t_end - self._origin - self.threads.now) > 0:
            time.sleep(delay)
        if self.threads.errors:
            self.stop()  # raises the first fault as a RuntimeFaultError

    def stop(self) -> None:
        """Stop and join the threads; raise the first fault of any."""
        self.threads.stop()


def threaded_runtime(modeler: WorldModeler, sensors: Sequence[SensorProcessor],
                     entities: Sequence[PeriodicEntity]) -> WallClockRuntime:
    """The real-time runtime (threads on the wall clock), paced by the team."""
    return WallClockRuntime(modeler, sensors, entities)


# -- engines -------------------------------------------------------------------------------
#: The two engines of the same semantics: ``fast`` (the default) and ``reference``, the
#: per-robot path as it stood before the speed work (issue 12), kept to prove that the
#: fast one changes nothing (tests/test_engines.py) and documented as slow.
ENGINES: tuple[str, ...] = ("fast", "reference")


def check_engine(engine: str) -> str:
    """``engine`` if it is one of :data:`ENGINES`; else a ValueError naming them."""
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}: choose one of {', '.join(ENGINES)}")
    return engine


# -- options -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Avoidance:
    """Range-scanner obstacle avoidance under every drive
    (:class:`~mapfocus.robot.avoidance.AvoidingAdapter`): the robot's
    ``radius`` and the clearance ``gap`` it keeps from the robots its range
    scanners see (m)."""

    radius: float
    gap: float


@dataclass(frozen=True)
class TeamOptions:
    """How :meth:`Team.build` sets every robot up (the defaults change nothing).

    Focus: ``focus`` replaces every rule set's focus; otherwise each rule
    set's metrics are kept and ``focus_on`` / ``strength`` (unless None)
    set its on/off switch and strength. Objects of the ``exempt`` types are
    never filtered. The Map Focuser refocuses every ``focuser_period`` s.

    Robots: ``robots`` (None: all of the world's) are the ids to build;
    ``avoidance`` gives robots, by id, obstacle avoidance; ``lean`` picks the
    lean behaviour-tree build (:mod:`mapfocus.bt.lean`) over stock py_trees.

    Computing: with a ``compute_rate`` (work units per second) every robot
    has one :class:`~mapfocus.robot.compute.Processor`, shared by its Map
    Focuser, message handling, tree and Selector, each kind of work priced
    by ``compute_costs``: a decision is committed once the processor has done
    its work, after the background work charged meanwhile, and the robot goes
    on running its committed behaviour until then (bounded on-board
    computing); None: free computation, nothing counted.

    Engine: ``engine`` picks each robot's Map Focuser and (unless
    :meth:`Team.build` is given a ``runtime_factory``) its runtime: ``fast``
    or ``reference`` (:data:`ENGINES`), the same semantics at different costs.
    """

    focus: FocusConfig | None = None
    focus_on: bool | None = None
    strength: float | None = None
    exempt: frozenset[str] = frozenset()
    focuser_period: float = 0.05
    robots: tuple[str, ...] | None = None
    avoidance: Mapping[str, Avoidance] = field(default_factory=dict, hash=False)
    lean: bool = True
    compute_rate: float | None = None
    compute_costs: ComputeCosts = DEFAULT_COSTS
    compute_schedule: str = "shared"
    #: By robot id: physics steps between two decisions and between two ticks,
    #: and the focuser's period (robots left out: every step, ``focuser_period``).
    control: Mapping[str, tuple[int, int, float]] = field(default_factory=dict, hash=False)
    engine: str = "fast"

    def __post_init__(self) -> None:
        check_engine(self.engine)

    @classmethod
    def for_scenario(cls, scenario: Scenario, *, engine: str = "fast") -> TeamOptions:
        """The options a scenario file sets: its focus switch and strength,
        the ablation's exempt types, each robot type's avoidance clearance and
        control rates, the computing rate; and the ``engine`` to run them on."""
        avoidance = {}
        control: dict[str, tuple[int, int, float]] = {}
        for entry in scenario.robots():
            kind = scenario.robot_types[entry.type]
            if kind.avoidance > 0:
                avoidance[entry.id] = Avoidance(kind.radius, kind.avoidance)
            c = kind.control
            if c != ControlSpec():
                control[entry.id] = (*c.steps(scenario.dt),
                                     cls.focuser_period if c.focus is None else c.focus)
        return cls(focus_on=scenario.focus.enabled, strength=scenario.focus.strength,
                   exempt=frozenset(scenario.ablation.focus_exempt), avoidance=avoidance,
                   compute_rate=scenario.compute.rate, compute_costs=scenario.compute.costs,
                   compute_schedule=scenario.compute.schedule,
                   control=control, engine=engine)

    def focus_for(self, rules: RuleSet) -> FocusConfig:
        """The focus a robot running ``rules`` gets."""
        cfg = self.focus or rules.focus
        if self.focus is None and (self.focus_on is not None or self.strength is not None):
            cfg = dataclasses.replace(
                cfg, enabled=cfg.enabled if self.focus_on is None else self.focus_on,
                strength=cfg.strength if self.strength is None else self.strength)
        return cfg.exempting(self.exempt) if self.exempt else cfg


# -- faults ----------------------------------------------------------------------------------
class FaultHooks(Protocol):
    """What a team reads of a world's faults, when the world has some (its
    ``fault_hooks``; the simulator's :class:`~mapfocus.sim.faults.FaultSchedule`):
    the robots stopped now, whose minds do not run (no decision, no tick),
    and where each robot's committed decision is reported (a fault may be
    triggered by what a robot runs)."""

    @property
    def halted(self) -> frozenset[str]:
        """The robots stopped now."""
        ...

    def observe(self, robot_id: str, behaviour: str | None, role: str | None) -> None:
        """``robot_id`` committed to ``behaviour`` (in CB ``role``)."""
        ...


# -- the team ------------------------------------------------------------------------------
#: The world a team runs over (its type is kept: ``Team[ScriptedWorld]``).
W = TypeVar("W", bound="World[RobotAdapter]")


@dataclass
class Member:
    """One robot of the team and its pipeline."""

    modeler: WorldModeler
    focuser: MapFocuser
    runtime: MemberRuntime
    ctx: RobotContext
    brain: RobotBrain


@dataclass
class Team(Generic[W]):
    """Robots of one world, stepped together on the world's clock."""

    world: W
    members: dict[str, Member]
    decisions: list[tuple[float, str, Decision]] = field(default_factory=list)
    record: bool = False
    #: Work units per second of every robot's processor (None: free computation).
    compute_rate: float | None = None
    #: The units each kind of work costs, and how a processor shares its
    #: capacity under overload (:data:`~mapfocus.lang.compute.SCHEDULES`).
    compute_costs: ComputeCosts = DEFAULT_COSTS
    compute_schedule: str = "shared"
    #: Each robot's decision in the making: (decision, time it is done if no
    #: more background work comes).
    pending: dict[str, tuple[Decision, float]] = field(default_factory=dict)
    #: Each robot's processor (made at its first bounded step; see :meth:`processor`).
    processors: dict[str, Processor] = field(default_factory=dict)
    #: By robot id: physics steps between two decisions and between two ticks
    #: (:class:`~mapfocus.lang.scenario.ControlSpec`); robots left out: every step.
    rates: dict[str, tuple[int, int]] = field(default_factory=dict)
    #: Physics steps taken so far (what the rates count).
    steps: int = 0
    #: The world's faults, if it has any (its ``fault_hooks``): see :class:`FaultHooks`.
    hooks: FaultHooks | None = None

    @property
    def brains(self) -> dict[str, RobotBrain]:
        return {rid: m.brain for rid, m in self.members.items()}

    @classmethod
    def build(cls, rules: RuleSet | Mapping[str, RuleSet], world: W, *,
              seed: int, options: TeamOptions | None = None,
              runtime_factory: RuntimeFactory | None = None,
              plugins: Plugins | None = None) -> Team[W]:
        """Compile ``rules`` (one set for all, or a set per robot id) for every
        robot of ``world`` (in id order), set up as ``options`` say, each with
        a runtime from ``runtime_factory`` (None: the simulated runtime of
        the options' engine). ``seed`` seeds every robot's own
        generator (with its rank). ``plugins`` builds the leaves: the bundle
        the rules were loaded with (see :func:`~mapfocus.robot.compiler.compile_robot`)."""
        opts = options or TeamOptions()
        if runtime_factory is None:
            runtime_factory = _RUNTIMES[opts.engine]
        members: dict[str, Member] = {}
        ids = sorted(opts.robots) if opts.robots is not None else sorted(
            r.robot_id for r in world.robots)
        for k, rid in enumerate(ids):
            own = rules if isinstance(rules, RuleSet) else rules[rid]
            members[rid] = _member(own, world.robot(rid), k, seed=seed, options=opts,
                                   runtime_factory=runtime_factory, plugins=plugins)
        rates = {rid: (c[0], c[1]) for rid, c in opts.control.items() if rid in members}
        hooks: FaultHooks | None = getattr(world, "fault_hooks", None)
        return cls(world, members, compute_rate=opts.compute_rate,
                   compute_costs=opts.compute_costs, compute_schedule=opts.compute_schedule,
                   rates=rates, hooks=hooks)

    def step(self) -> list[tuple[str, Decision]]:
        """Sense and focus up to now, decide and tick every robot, move the world;
        each robot's decision, in id order."""
        t = self.world.now
        for m in self.members.values():
            m.runtime.run_until(t + 1e-9)
        decided: list[tuple[str, Decision]] = []
        k = self.steps
        hooks = self.hooks
        for rid, m in self.members.items():
            if hooks is not None and rid in hooks.halted:
                continue  # stopped: its mind does not run (its sensors do)
            rate = self.rates.get(rid)
            deciding, ticking = (True, True) if rate is None else (k % rate[0] == 0,
                                                                   k % rate[1] == 0)
            if self.compute_rate is not None:
                decision = self._bounded(rid, m, t, deciding=deciding, ticking=ticking)
            elif deciding and ticking:
                decision = m.brain.step()
            else:
                decision = m.brain.decide() if deciding else None
                if decision is not None:
                    m.brain.commit(decision)
                if ticking:
                    m.brain.tick()
            if decision is not None:
                decided.append((rid, decision))
                if hooks is not None:
                    hooks.observe(rid, decision.behaviour, decision.role)
                if self.record:
                    self.decisions.append((t, rid, decision))
        self.world.step()
        self.steps = k + 1
        return decided

    def processor(self, rid: str) -> Processor:
        """Robot ``rid``'s processor (made on first use; it counts background
        work when the robot was built with a rate, :func:`_member`)."""
        proc = self.processors.get(rid)
        if proc is None or proc.rate != self.compute_rate:
            assert self.compute_rate is not None
            proc = self.processors[rid] = Processor(
                self.compute_rate, self.compute_costs, self.members[rid].ctx.work,
                self.compute_schedule)
        return proc

    def _bounded(self, rid: str, m: Member, t: float, *, deciding: bool = True,
                 ticking: bool = True) -> Decision | None:
        """Pay the background work charged since the last step, commit the
        decision in the making once its work is done, start the next one at
        once, and tick; the decision committed now, if any."""
        proc = self.processor(rid)
        proc.advance(t)
        committed = None
        pending = self.pending.get(rid)
        if pending is not None and proc.ready(t):
            m.brain.commit(pending[0])
            proc.commit(t)
            committed, pending = pending[0], None
            del self.pending[rid]
        if pending is None and deciding:
            decision = m.brain.decide()
            done = proc.start(t, decision.tally())
            if proc.ready(t):  # no work: committed at once
                m.brain.commit(decision)
                proc.commit(t)
                committed = decision
            else:
                self.pending[rid] = (decision, done)
        if ticking:
            m.brain.tick()
        return committed

    def work(self) -> Work:
        """All the work every robot's processor counted (empty when computation is free)."""
        out = Work()
        for proc in self.processors.values():
            out.add(proc.total())
        return out

    def latencies(self) -> list[float]:
        """The seconds from decide to commit of every committed decision, robot by robot."""
        return [x for _, proc in sorted(self.processors.items()) for x in proc.latencies]

    def run(self, steps: int) -> None:
        for _ in range(steps):
            self.step()

    def close(self) -> None:
        """Stop every runtime that runs threads (all of them, even if one
        raises; then the first fault is raised). Simulated runtimes need nothing."""
        first: BaseException | None = None
        for m in self.members.values():
            if isinstance(m.runtime, _Stoppable):
                try:
                    m.runtime.stop()
                except Exception as exc:  # stop the others before reporting it
                    first = first or exc
        if first is not None:
            raise first

    def __enter__(self) -> Team[W]:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def _member(rules: RuleSet, robot: RobotAdapter, k: int, *, seed: int, options: TeamOptions,
            runtime_factory: RuntimeFactory, plugins: Plugins | None = None) -> Member:
    rid = robot.robot_id
    modeler = WorldModeler(types=rules.types)
    focused = FocusedMap()
    avoid = options.avoidance.get(rid)
    adapter = robot if avoid is None else AvoidingAdapter(robot, focused, radius=avoid.radius,
                                                          gap=avoid.gap)
    ctx = RobotContext(rid, adapter, focused, np.random.default_rng([seed, k]))
    focus = options.focus_for(rules)
    # ctx.state includes the partner the handshake set: partner metrics see it.
    focuser = _FOCUSERS[options.engine](modeler.view, focus, ctx.state,
                         period=options.control[rid][2] if rid in options.control
                         else options.focuser_period, name=f"focuser-{rid}",
                         focused_map=focused)
    sensors: Sequence[SensorProcessor] = robot.sensors()
    entity: PeriodicEntity = focuser
    if options.compute_rate is not None:
        # Bounded computation: the tree, the radio and the focuser charge the
        # robot's processor (free computation counts nothing and wraps nothing).
        ctx.work = Work()
        sensors = metered_sensors(sensors, ctx.work)
        entity = MeteredFocuser(focuser, modeler.view, ctx.work, focus_on=not focus.off)
    runtime = runtime_factory(modeler, sensors, [entity])
    return Member(modeler, focuser, runtime, ctx,
                  compile_robot(rules, ctx, lean=options.lean, plugins=plugins))


#: Each engine's Map Focuser and simulated runtime (the same constructors).
_FOCUSERS: dict[str, type[MapFocuser]] = {"fast": FastMapFocuser, "reference": MapFocuser}
_RUNTIMES: dict[str, RuntimeFactory] = {"fast": fast_runtime, "reference": simulated_runtime}
