"""Declared control rates (issue 12, point 2): how often a robot decides, ticks its
tree and refocuses are parameters of its robot type, whole numbers of physics steps,
checked by validate; left out, nothing changes (every step, 0.05 s)."""

from __future__ import annotations

import contextlib
import dataclasses
from pathlib import Path

import pytest

from mapfocus.diagnostics import Diagnostics
from mapfocus.lang.scenario import ControlSpec, check_scenario, load_scenario
from mapfocus.robot.team import Team, TeamOptions
from mapfocus.sim.run import load_team_rules
from mapfocus.sim.world import SimWorld

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "scenarios" / "foraging.yaml"


SHIPPED_CONTROL = "    control: {decide: 0.1, tick: 0.1, focus: 0.1}\n"


def _with_control(tmp_path: Path, control: str) -> Path:
    shipped = SHIPPED.read_text()
    assert SHIPPED_CONTROL in shipped
    text = shipped.replace(SHIPPED_CONTROL, f"    control: {control}\n")
    path = tmp_path / "s.yaml"
    path.write_text(text.replace("../rules/foraging.yaml", str(ROOT / "rules" / "foraging.yaml")))
    return path


@pytest.mark.parametrize(("control", "key"), [
    ("{decide: 0.07}", "decide"), ("{tick: 0.025}", "tick"), ("{focus: 0.12}", "focus")])
def test_a_period_that_is_not_whole_physics_steps_is_a_located_error(
        tmp_path: Path, control: str, key: str) -> None:
    sink = Diagnostics()
    assert check_scenario(_with_control(tmp_path, control), sink) is None
    [d] = [d for d in sink.items if d.severity == "error"]
    assert d.code == "control-period" and d.key_path == f"robot_types.forager.control.{key}"
    assert d.mark.line > 1 and "dt = 0.05 s" in d.message


def test_whole_periods_validate_and_reach_the_team(tmp_path: Path) -> None:
    sc = load_scenario(_with_control(tmp_path, "{decide: 0.1, tick: 0.1, focus: 0.2}"))
    assert sc.robot_types["forager"].control == ControlSpec(0.1, 0.1, 0.2)
    opts = TeamOptions.for_scenario(sc)
    assert set(opts.control.values()) == {(2, 2, 0.2)}
    with contextlib.chdir(ROOT):  # the shipped scenario's mind runs at 10 Hz
        shipped = TeamOptions.for_scenario(load_scenario(SHIPPED))
    assert set(shipped.control.values()) == {(2, 2, 0.1)}


def test_a_robot_decides_and_ticks_at_its_declared_rate(tmp_path: Path) -> None:
    sc = load_scenario(_with_control(tmp_path, "{decide: 0.2, tick: 0.1, focus: 0.2}"))
    world = SimWorld(sc)
    team = Team.build(load_team_rules(sc), world, seed=1, options=TeamOptions.for_scenario(sc))
    ticks = {rid: 0 for rid in team.members}
    for rid, m in team.members.items():
        tick = m.brain.tree.tick

        def counted(rid: str = rid, tick=tick) -> None:  # type: ignore[no-untyped-def]
            ticks[rid] += 1
            tick()
        m.brain.tree.tick = counted  # type: ignore[method-assign,assignment]
    team.record = True
    for _ in range(40):  # 2 s of physics at dt = 0.05
        team.step()
    times = sorted({round(t, 6) for t, _, _ in team.decisions})
    assert times == [round(0.2 * k, 6) for k in range(10)]
    assert set(ticks.values()) == {20}  # every other step
    assert {m.focuser.period for m in team.members.values()} == {0.2}


def test_left_out_the_rates_are_every_step() -> None:
    spec = ControlSpec()
    assert spec.steps(0.05) == (1, 1)
    assert dataclasses.replace(spec, decide=0.05).steps(0.05) == (1, 1)
