"""End to end on the scripted backend: the shipped foraging rules bring items
home by the explicit handshake, each delivery made by a leader with a mate
that had committed to it."""

from __future__ import annotations

from pathlib import Path

from mapfocus.lang.rules import load_rules
from mapfocus.robot.team import Team
from mapfocus.sim.kinematic import HomeArea, RobotSpec, ScriptedWorld

ROOT = Path(__file__).resolve().parents[1]


def test_a_team_brings_items_home_with_mates() -> None:
    rules = load_rules(ROOT / "rules" / "foraging.yaml")
    world = ScriptedWorld(arena=(6, 6), home=HomeArea.corner(1.2, arena=(6, 6)),
                          items={"i0": (3.0, 2.5), "i1": (4.0, 4.0)},
                          robots=[RobotSpec(f"r{k}", (1.5 + k, 3.0)) for k in range(4)], seed=5)
    team = Team.build(rules, world, seed=5)
    mates: list[tuple[str, str | None, str | None]] = []
    for _ in range(6000):
        before = {rid: m.ctx.partner for rid, m in team.members.items()}
        n = len(world.delivered)
        team.step()
        for d in world.delivered[n:]:
            mate = before[d.robot]
            mates.append((d.robot, mate, None if mate is None else before[mate]))
        if len(world.delivered) == 2:
            break
    assert sorted(d.item for d in world.delivered) == ["i0", "i1"]
    # the leader had a mate, and that mate had the leader as its partner
    assert all(mate is not None and back == leader for leader, mate, back in mates), mates
