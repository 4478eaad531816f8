"""Sector coverage, a coordination design shipped in YAML alone (scenarios/sectors.yaml,
rules/sectors.yaml, behaviours/sectors.yaml, rules/sector-messages.yaml): robots
claim quarters of the arena by broadcast (the `sectors` protocol settles conflicts),
search their own, report the items they see in another robot's quarter to that
robot, which fetches them with a mate (the recruit protocol). Validated, drawn, its
protocol's conflict rule and the reports checked in a run, and run to completion."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path

import pytest
from helpers import run_cli

from mapfocus.diagnostics import Diagnostics
from mapfocus.lang.rules import check_rules
from mapfocus.lang.scenario import check_scenario, load_scenario
from mapfocus.robot.team import Team, TeamOptions
from mapfocus.sim.run import load_team_rules
from mapfocus.sim.world import SimWorld

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "sectors.yaml"
FILES = [ROOT / "behaviours" / "sectors.yaml", ROOT / "rules" / "sectors.yaml",
         ROOT / "rules" / "sector-messages.yaml"]


def _sector(x: float, y: float) -> int:
    return int(x // 5) + 2 * int(y // 5)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_the_design_validates(path: Path) -> None:
    sink = Diagnostics()
    assert check_rules(path, sink) is not None, [d.format() for d in sink.items]
    assert sink.items == []


def test_the_scenario_validates() -> None:
    sink = Diagnostics()
    assert check_scenario(SCENARIO, sink) is not None, [d.format() for d in sink.items]


def test_the_design_is_drawn(tmp_path: Path) -> None:
    for what, name in (("behaviours", "b.svg"), ("fsa", "f.svg")):
        done = run_cli("graph", str(ROOT / "rules" / "sectors.yaml"), "--what", what,
                       "-o", str(tmp_path / name), cwd=ROOT)
        assert done.returncode == 0, done.stderr
        assert "SEARCH-SECTOR" in (tmp_path / name).read_text() or what == "fsa"


def _team(seed: int, robots: int = 4) -> tuple[SimWorld, Team[SimWorld]]:
    sc = load_scenario(SCENARIO)
    sc = dataclasses.replace(sc, seed=seed, team=dataclasses.replace(sc.team, size=robots))
    world = SimWorld(sc)
    team = Team.build(load_team_rules(sc), world, seed=seed,
                      options=TeamOptions.for_scenario(sc))
    return world, team


def _claims(team: Team[SimWorld]) -> dict[str, tuple[int, int, str]]:
    """Each robot's sector, lost claims, and the state of its claimer role."""
    return {rid: (m.ctx.variables["sector"], m.ctx.variables["tries"],
                  m.ctx.extras["protocols"].sessions["sectors"].roles["claimer"].state_name)
            for rid, m in team.members.items()}


@pytest.mark.parametrize("seed", [1, 3])
def test_every_robot_ends_up_owning_a_sector_of_its_own(seed: int) -> None:
    world, team = _team(seed)
    for _ in range(int(20 / world.dt)):  # 20 s: claims, conflicts, settling
        team.step()
    claims = _claims(team)
    assert sorted(sector for sector, _, _ in claims.values()) == [0, 1, 2, 3], claims
    assert {state for _, _, state in claims.values()} == {"owner"}, claims


def test_more_robots_than_sectors_leave_four_owners_and_helpers() -> None:
    """Conflicts end: the four lowest ranks own the four sectors, each once; the
    others lost every sector and stop claiming (they help)."""
    world, team = _team(2, robots=8)
    for _ in range(int(30 / world.dt)):
        team.step()
    claims = _claims(team)
    owners = sorted(sector for sector, _, state in claims.values() if state == "owner")
    assert owners == [0, 1, 2, 3], claims
    assert all(tries == 4 for _, tries, state in claims.values() if state != "owner"), claims
    world.take_events()
    quiet = sum(" claim to " in e for _ in range(int(10 / world.dt))
                for e in _stepped(world, team))
    assert quiet <= 4 * 5 + 4  # settled: the owners' refreshes, every 2 s, and no more


def test_an_item_seen_in_another_sector_reaches_its_owners_map() -> None:
    """The report becomes the item in the owner's world model, told by the reporter."""
    world, team = _team(1)
    told: set[tuple[str, str]] = set()
    for _ in range(int(120 / world.dt)):
        team.step()
        for rid, m in team.members.items():
            for obj in m.modeler.view.snapshot().values():
                if obj.type == "item" and obj.source.startswith("msg:"):
                    told.add((rid, obj.source))  # "msg:<sender>#<n>": the report
        if told:
            break
    assert told, "no item was reported in 120 s"
    owner, source = next(iter(sorted(told)))
    reporter = source.removeprefix("msg:").split("#")[0]
    assert reporter != owner and reporter in team.members


def _stepped(world: SimWorld, team: Team[SimWorld]) -> list[str]:
    team.step()
    return world.take_events()


SEEDS = (1, 3)


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_sector_coverage_completes_without_refused_moves(
        early_run: Callable[[str], tuple[int, str, str]], seed: int) -> None:
    """Run to completion (started as the suite begins, tests/conftest.py)."""
    code, out, err = early_run(f"sectors-{seed}")
    assert code == 0, err[-2000:]
    result = json.loads(out)
    assert result["delivered"] == result["pucks"] and not result["timed_out"]
    assert result["violations"] == 0
    assert result["messages"]
