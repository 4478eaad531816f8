"""A team of robots, each with its own World Modeler, Map Focuser and compiled brain.

This is the glue of the architecture for one robot, repeated per robot:
sensors -> World Modeler -> world model -> Map Focuser -> focused map ->
Selector -> behaviour tree -> adapter. :class:`Team` runs it in lockstep on
simulated time over any backend whose robots implement
:class:`~mapfocus.robot.adapter.RobotAdapter` (here the scripted kinematic
backend; the pymunk simulator and real robots plug in the same way).

>>> from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld
>>> from mapfocus.lang.rules import load_rules
>>> world = ScriptedWorld(items={"i0": (3, 3)}, robots=[RobotSpec("r0", (5, 5)),
...                                                   RobotSpec("r1", (6, 5))], seed=1)
>>> team = Team.build(load_rules("rules/foraging.yaml"), world, seed=1)
>>> team.run(20)
>>> sorted(team.brains)
['r0', 'r1']
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.lang.rules import RuleSet
from mapfocus.lang.selector import Decision
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.modeler import WorldModeler
from mapfocus.robot.actions import RobotContext
from mapfocus.robot.avoidance import AvoidingAdapter
from mapfocus.robot.compiler import RobotBrain, compile_robot
from mapfocus.runtime.simulated import SimulatedRuntime


@dataclass
class Member:
    """One robot of the team and its pipeline."""

    modeler: WorldModeler
    focuser: MapFocuser
    runtime: SimulatedRuntime
    ctx: RobotContext
    brain: RobotBrain


@dataclass
class Team:
    """Robots of one world, stepped together on the world's clock."""

    world: Any
    members: dict[str, Member]
    decisions: list[tuple[float, str, Decision]] = field(default_factory=list)
    record: bool = False
    #: Selector work units per second (None: decisions take no time).
    compute_rate: float | None = None
    #: Each robot's decision in the making: (decision, time it is done).
    pending: dict[str, tuple[Decision, float]] = field(default_factory=dict)

    @property
    def brains(self) -> dict[str, RobotBrain]:
        return {rid: m.brain for rid, m in self.members.items()}

    @classmethod
    def build(cls, rules: RuleSet | Mapping[str, RuleSet], world: Any, *, seed: int,
              focus: FocusConfig | None = None, focus_switch: tuple[bool, float | None] | None
              = None, lean: bool = True, robots: Iterable[str] | None = None,
              avoidance: Mapping[str, tuple[float, float]] | None = None,
              exempt: Iterable[str] = (), compute_rate: float | None = None) -> Team:
        """Compile ``rules`` (one set for all, or a set per robot id) for every
        robot of ``world`` (in id order).

        ``focus`` replaces every rule set's focus; ``focus_switch``
        ``(enabled, strength)`` keeps each rule set's metrics and sets only the
        on/off switch and (unless None) the strength. ``avoidance`` gives
        robots ``(radius, gap)`` of the range-scanner obstacle avoidance
        (:class:`~mapfocus.robot.avoidance.AvoidingAdapter`) under every drive.
        Objects of the ``exempt`` types are never filtered by focus. With a
        ``compute_rate`` (work units per second) each decision takes
        ``decision.work / compute_rate`` seconds: the robot goes on running
        its committed behaviour until the new decision is done (bounded
        on-board computing); None: decisions are instantaneous.
        """
        members: dict[str, Member] = {}
        ids = sorted(robots) if robots is not None else sorted(r.robot_id for r in world.robots)
        for k, rid in enumerate(ids):
            robot = world.robot(rid)
            own = rules if isinstance(rules, RuleSet) else rules[rid]
            cfg = focus or _switched(own.focus, focus_switch)
            if exempt:
                cfg = cfg.exempting(frozenset(exempt))
            members[rid] = _member(own, rid, robot, k, seed=seed, focus=cfg, lean=lean,
                                   avoid=(avoidance or {}).get(rid))
        return cls(world, members, compute_rate=compute_rate)

    def step(self) -> list[tuple[str, Decision]]:
        """Sense and focus up to now, decide and tick every robot, move the world;
        each robot's decision, in id order."""
        t = self.world.now
        for m in self.members.values():
            m.runtime.run_until(t + 1e-9)
        decided: list[tuple[str, Decision]] = []
        for rid, m in self.members.items():
            decision = m.brain.step() if self.compute_rate is None else self._bounded(rid, m, t)
            if decision is not None:
                decided.append((rid, decision))
                if self.record:
                    self.decisions.append((t, rid, decision))
        self.world.step()
        return decided

    def _bounded(self, rid: str, m: Member, t: float) -> Decision | None:
        """Commit the decision in the making once its work is done, start the
        next one at once, and tick; the decision committed now, if any."""
        assert self.compute_rate is not None
        committed = None
        pending = self.pending.get(rid)
        if pending is not None and pending[1] <= t + 1e-9:
            m.brain.commit(pending[0])
            committed, pending = pending[0], None
            del self.pending[rid]
        if pending is None:
            decision = m.brain.decide()
            done = t + decision.work / self.compute_rate
            if done <= t + 1e-9:  # no work: committed at once
                m.brain.commit(decision)
                committed = decision
            else:
                self.pending[rid] = (decision, done)
        m.brain.tick()
        return committed

    def run(self, steps: int) -> None:
        for _ in range(steps):
            self.step()


def _switched(focus: FocusConfig, switch: tuple[bool, float | None] | None) -> FocusConfig:
    if switch is None:
        return focus
    enabled, strength = switch
    return dataclasses.replace(focus, enabled=enabled,
                               strength=focus.strength if strength is None else strength)


def _member(rules: RuleSet, rid: str, robot: Any, k: int, *, seed: int, focus: FocusConfig,
            lean: bool, avoid: tuple[float, float] | None = None) -> Member:
    modeler = WorldModeler(types=rules.types)
    focused = FocusedMap()
    adapter = robot if avoid is None else AvoidingAdapter(robot, focused, radius=avoid[0],
                                                          gap=avoid[1])
    ctx = RobotContext(rid, adapter, focused, np.random.default_rng([seed, k]))
    # ctx.state includes the partner the handshake set: partner metrics see it.
    focuser = MapFocuser(modeler.view, focus, ctx.state, period=0.05,
                         name=f"focuser-{rid}", focused_map=focused)
    runtime = SimulatedRuntime(modeler, robot.sensors(), [focuser], record=False)
    return Member(modeler, focuser, runtime, ctx, compile_robot(rules, ctx, lean=lean))
