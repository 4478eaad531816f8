"""A team of robots, each with its own World Modeler, Map Focuser and compiled brain.

This is the glue of the architecture for one robot, repeated per robot:
sensors -> World Modeler -> world model -> Map Focuser -> focused map ->
Selector -> behaviour tree -> adapter. :class:`Team` runs it in lockstep on
simulated time over any backend whose robots implement
:class:`~mapfocus.adapter.RobotAdapter` (here the scripted kinematic
backend; the pymunk simulator and real robots plug in the same way).

>>> from mapfocus.backend.scripted import RobotSpec, ScriptedWorld
>>> from mapfocus.rules import load_rules
>>> world = ScriptedWorld(items={"i0": (3, 3)}, robots=[RobotSpec("r0", (5, 5)),
...                                                   RobotSpec("r1", (6, 5))], seed=1)
>>> team = Team.build(load_rules("rules/foraging.yaml"), world, seed=1)
>>> team.run(20)
>>> sorted(team.brains)
['r0', 'r1']
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mapfocus.compiler import RobotBrain, compile_robot
from mapfocus.focus import FocusConfig
from mapfocus.focusedmap import FocusedMap
from mapfocus.focuser import MapFocuser
from mapfocus.modeler import WorldModeler
from mapfocus.primitives import RobotContext
from mapfocus.rules import RuleSet
from mapfocus.runtime.simulated import SimulatedRuntime
from mapfocus.selector import Decision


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

    @property
    def brains(self) -> dict[str, RobotBrain]:
        return {rid: m.brain for rid, m in self.members.items()}

    @classmethod
    def build(cls, rules: RuleSet, world: Any, *, seed: int, focus: FocusConfig | None = None,
              lean: bool = True, robots: Iterable[str] | None = None) -> Team:
        """Compile ``rules`` for every robot of ``world`` (in id order)."""
        members: dict[str, Member] = {}
        ids = sorted(robots) if robots is not None else sorted(r.robot_id for r in world.robots)
        for k, rid in enumerate(ids):
            robot = world.robot(rid)
            modeler = WorldModeler(types=rules.types)
            focused = FocusedMap()
            ctx = RobotContext(rid, robot, focused, np.random.default_rng([seed, k]))
            # ctx.state includes the partner the handshake set: partner metrics see it.
            focuser = MapFocuser(modeler.view, focus or rules.focus, ctx.state, period=0.05,
                                 name=f"focuser-{rid}", focused_map=focused)
            runtime = SimulatedRuntime(modeler, robot.sensors(), [focuser], record=False)
            members[rid] = Member(modeler, focuser, runtime, ctx, compile_robot(rules, ctx,
                                                                                lean=lean))
        return cls(world, members)

    def step(self) -> None:
        """Sense and focus up to now, decide and tick every robot, move the world."""
        t = self.world.now
        for m in self.members.values():
            m.runtime.run_until(t + 1e-9)
        for rid, m in self.members.items():
            decision = m.brain.step()
            if self.record:
                self.decisions.append((t, rid, decision))
        self.world.step()

    def run(self, steps: int) -> None:
        for _ in range(steps):
            self.step()
