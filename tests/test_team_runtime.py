"""A team's runtime comes from a factory: the simulated one by default, and
the threaded one a real robot runs, over the same world and the same brains."""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from pathlib import Path

import pytest

from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.small import FastMapFocuser
from mapfocus.lang.rules import load_rules
from mapfocus.model.modeler import SensorProcessor, WorldModeler
from mapfocus.robot.team import (
    Avoidance,
    Team,
    TeamOptions,
    WallClockRuntime,
    threaded_runtime,
)
from mapfocus.runtime import PeriodicEntity, RuntimeFaultError
from mapfocus.runtime.fast import FastRuntime
from mapfocus.runtime.simulated import SimulatedRuntime
from mapfocus.runtime.threaded import ThreadedRuntime
from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

ROOT = Path(__file__).resolve().parents[1]
RULES = load_rules(ROOT / "rules" / "foraging.yaml")
STEPS = 12  # 0.6 s of world time at dt = 0.05: the test takes about that long


def _world() -> ScriptedWorld:
    return ScriptedWorld(items={"i0": (5.5, 5.0), "i1": (3.0, 7.0)}, dt=0.05, seed=4,
                         robots=[RobotSpec("r0", (5.0, 5.0)), RobotSpec("r1", (6.0, 5.0))])


def _mapfocus_threads() -> list[str]:
    return [t.name for t in threading.enumerate() if t.name.startswith("mapfocus-")]


def test_by_default_every_robot_runs_on_the_fast_engine_s_simulated_runtime() -> None:
    team = Team.build(RULES, _world(), seed=1)
    assert all(type(m.runtime) is FastRuntime for m in team.members.values())
    assert all(type(m.focuser) is FastMapFocuser for m in team.members.values())
    team.close()  # nothing to stop
    team = Team.build(RULES, _world(), seed=1, options=TeamOptions(engine="reference"))
    assert all(type(m.runtime) is SimulatedRuntime for m in team.members.values())
    assert all(type(m.focuser) is MapFocuser for m in team.members.values())


def test_a_team_runs_on_the_threaded_runtime_paced_by_the_wall_clock() -> None:
    world = _world()
    start = time.monotonic()
    with Team.build(RULES, world, seed=1, runtime_factory=threaded_runtime) as team:
        runtimes = [m.runtime for m in team.members.values()]
        assert all(isinstance(rt, WallClockRuntime) for rt in runtimes)
        assert all(isinstance(rt.threads, ThreadedRuntime) for rt in runtimes)  # type: ignore[attr-defined]
        decided = [team.step() for _ in range(STEPS)]
        assert sorted(_mapfocus_threads()) == sorted(
            f"mapfocus-{kind}-{name}" for rid in ("r0", "r1")
            for kind, name in (("sensor", "camera"), ("sensor", "range"), ("sensor", "radio"),
                               ("entity", f"focuser-{rid}")))
    elapsed = time.monotonic() - start
    assert _mapfocus_threads() == []  # closed: every thread joined
    # Paced: the world's 0.55 s before the last step took at least as long on the wall clock.
    assert elapsed >= (STEPS - 1) * world.dt
    assert world.tick == STEPS
    # The sensor threads filled each robot's world model, the Map Focuser its focused map,
    # and the brains decided on them.
    for rid, m in team.members.items():
        seen = {o.id for o in m.modeler.view.snapshot().values()
                if o.source == "sensor:camera"}
        assert "i0" in seen, rid
        assert "i0" in m.ctx.focused_map
    assert {rid for step in decided for rid, _ in step} == {"r0", "r1"}


class _Broken:
    """A sensor whose interpretation fails: the fault must reach the team."""

    name, period, latency = "broken", 0.01, 0.0

    def read(self, t: float) -> float:
        return t

    def interpret(self, reading: float, world: object, t: float) -> list[object]:
        raise ZeroDivisionError("a bad frame")


def _with_broken_sensor(modeler: WorldModeler, sensors: Sequence[SensorProcessor],
                        entities: Sequence[PeriodicEntity]) -> WallClockRuntime:
    return threaded_runtime(modeler, [*sensors, _Broken()], entities)  # type: ignore[list-item]


def test_a_fault_in_a_sensor_thread_stops_the_team() -> None:
    team = Team.build(RULES, _world(), seed=1, runtime_factory=_with_broken_sensor)
    with pytest.raises(RuntimeFaultError, match="mapfocus-sensor-broken raised ZeroDivision"):
        try:
            for _ in range(STEPS):
                team.step()
        finally:
            team.close()
    assert _mapfocus_threads() == []


def test_options_reach_every_robot() -> None:
    world = _world()
    opts = TeamOptions(focus_on=False, exempt=frozenset({"item"}), focuser_period=0.1,
                       robots=("r1",), avoidance={"r1": Avoidance(0.15, 0.2)}, compute_rate=5.0)
    team = Team.build(RULES, world, seed=1, options=opts)
    (member,) = team.members.values()
    assert list(team.members) == ["r1"] and team.compute_rate == 5.0
    assert member.focuser.period == 0.1
    assert member.ctx.adapter is not world.robot("r1")  # wrapped by the avoidance
    cfg = opts.focus_for(RULES)
    assert cfg.off and cfg.metrics == RULES.focus.metrics
    whole = FocusConfig({})
    assert TeamOptions(focus=whole, focus_on=False).focus_for(RULES) is whole  # not switched
    assert TeamOptions().focus_for(RULES) is RULES.focus
