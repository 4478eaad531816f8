"""The authoring guide's example files validate and its commands run."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from mapfocus.cli import main

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "authoring.md"


def _commands() -> list[list[str]]:
    blocks = re.findall(r"```sh\n(.*?)```", GUIDE.read_text(), flags=re.S)
    lines = [ln.split("#")[0].strip() for b in blocks for ln in b.splitlines()]
    return [shlex.split(ln)[1:] for ln in lines if ln.startswith("mapfocus ")]


def test_guide_commands_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    commands = _commands()
    assert len(commands) >= 4
    for args in commands:
        args = [str(tmp_path / a) if a.endswith((".svg", ".png")) else str(ROOT / a)
                if a.startswith("docs/") else a for a in args]
        assert main(args) == 0, args
    assert {p.suffix for p in tmp_path.iterdir()} == {".svg", ".png"}


def test_sentry_example_compiles_and_ticks() -> None:
    import numpy as np

    from mapfocus.lang.rules import load_rules
    from mapfocus.robot.team import Team
    from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

    rules = load_rules(ROOT / "docs" / "examples" / "sentry-rules.yaml")
    world = ScriptedWorld(robots=[RobotSpec("s1", (2, 2)), RobotSpec("s2", (3, 2))], seed=2)
    team = Team.build(rules, world, seed=2)
    team.record = True
    team.run(100)
    assert {d.key for _, _, d in team.decisions} == {"GUARD"}
    assert np.isfinite(world.position("s1").x)


def test_the_assign_example_starts_a_behaviour_from_a_protocol() -> None:
    """docs/examples/assign-*.yaml: a protocol's transition sets var.task and the
    Selector starts FETCH; before any assignment the robots run Assign."""
    from mapfocus.lang.rules import load_rules
    from mapfocus.robot.team import Team
    from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

    rules = load_rules(ROOT / "docs" / "examples" / "assign-rules.yaml")
    world = ScriptedWorld(robots=[RobotSpec("a", (2, 2)), RobotSpec("b", (3, 2))], seed=1)
    team = Team.build(rules, world, seed=1)
    team.record = True
    team.run(60)
    keys = [(rid, d.key) for _, rid, d in team.decisions]
    assert ("a", "Assign") in keys and ("b", "Assign") in keys
    assert keys[-1][1] == "FETCH" and keys[-2][1] == "FETCH"
    assert {m.ctx.variables["task"] for m in team.members.values()} == {"fetch"}
