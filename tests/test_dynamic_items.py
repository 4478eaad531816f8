"""Issue 16, point 3: items that an outside process moves or takes away.

The world alone (no team: nothing is ever held) for the rates, short team
runs for the stale memory and the engines; every run a few simulated
seconds to two minutes of an empty-handed world, in this process.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import pytest

from mapfocus.lang.scenario import (
    DynamicItemsSpec,
    ItemsSpec,
    RobotEntry,
    Scenario,
    TeamSpec,
    load_scenario,
)
from mapfocus.robot.team import ENGINES, Team, TeamOptions
from mapfocus.sim.run import load_team_rules, run_scenario
from mapfocus.sim.world import SimWorld

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = load_scenario(ROOT / "scenarios" / "foraging.yaml")
RELOCATE = re.compile(r"relocate (i\d+) \((\S+), (\S+)\) -> \((\S+), (\S+)\)")


def _world_run(sc: Scenario, seconds: float) -> tuple[SimWorld, list[str], float]:
    """Step the world alone; its events and the free item-seconds it had."""
    world = SimWorld(sc)
    events: list[str] = []
    exposure = 0.0
    while world.now < seconds - 1e-9:
        exposure += sum(1 for i, (x, y, holder) in world.item_states().items()
                        if holder is None and not world.in_home(x, y)) * sc.dt
        world.step()
        events += world.take_events()
    return world, events, exposure


def test_items_move_and_vanish_at_the_declared_rates() -> None:
    relocate, vanish = 0.05, 0.01
    sc = SCENARIO.with_overrides(relocate_rate=relocate, vanish_rate=vanish)
    world, events, exposure = _world_run(sc, 100.0)
    moved = [e for e in events if e.startswith("relocate ")]
    gone = [e for e in events if e.startswith("vanish ")]
    for count, rate in ((len(moved), relocate), (len(gone), vanish)):
        mean = rate * exposure  # Poisson in the free item-seconds: 4.5 sd
        assert abs(count - mean) <= 4.5 * math.sqrt(mean) + 1, (count, mean)
    assert world.relocated == len(moved) and len(world.vanished) == len(gone) > 0
    assert set(world.vanished).isdisjoint(world.item_states())
    # Each relocation is to a free place inside the items' margin, outside home.
    r, inset = sc.items.radius, sc.items.margin + sc.items.radius
    for e in moved:
        m = RELOCATE.fullmatch(e)
        assert m is not None, e
        x, y = float(m.group(4)), float(m.group(5))
        assert inset <= x <= sc.arena.width - inset and inset <= y <= sc.arena.height - inset
        assert not (world.in_home(x, y) or world.in_home(x - r, y - r))


def test_a_held_item_is_never_moved() -> None:
    # r0 starts beside i0 and grips it; every item is relocated about once a second.
    sc = dataclasses.replace(
        SCENARIO, items=ItemsSpec(positions=((5.0, 5.0), (7.0, 7.0), (3.0, 7.0))),
        team=TeamSpec(members=(RobotEntry("r0", "forager", (4.75, 5.0), 0.0),
                               RobotEntry("r1", "forager", (8.0, 3.0), 0.0))),
        dynamic_items=DynamicItemsSpec(relocate_rate=1.0))
    world = SimWorld(sc)
    assert world.robot("r0").grip() and world.holder("i0") == "r0"
    events: list[str] = []
    for _ in range(200):
        world.step()
        events += world.take_events()
    moved = {RELOCATE.fullmatch(e).group(1) for e in events  # type: ignore[union-attr]
             if e.startswith("relocate ")}
    assert moved == {"i1", "i2"} and world.holder("i0") == "r0"


def test_with_vanishing_items_the_mission_completes_when_all_are_gone() -> None:
    sc = SCENARIO.with_overrides(vanish_rate=0.5, items=3)
    result = run_scenario(sc, time_limit=60.0)
    s = result.summary()
    assert not s["timed_out"] and s["completion_s"] is not None and s["completion_s"] < 60
    assert s["vanished"] + s["delivered"] == 3 and s["relocated"] == 0
    assert (s["vanish_rate"], s["relocate_rate"]) == (0.5, 0.0)


def test_the_same_seed_gives_the_same_trace() -> None:
    sc = SCENARIO.with_overrides(relocate_rate=0.05, vanish_rate=0.01)
    a, b = (run_scenario(sc, time_limit=10.0).trace_sha256 for _ in range(2))
    c = run_scenario(sc.with_overrides(seed=3), time_limit=10.0).trace_sha256
    assert a == b != c != run_scenario(SCENARIO, time_limit=10.0).trace_sha256


def _team(sc: Scenario, engine: str = "fast") -> tuple[SimWorld, Team[SimWorld]]:
    world = SimWorld(sc, engine=engine)
    return world, Team.build(load_team_rules(sc), world, seed=sc.seed,
                             options=TeamOptions.for_scenario(sc, engine=engine))


def test_a_world_model_keeps_the_stale_place_until_the_camera_sees_it() -> None:
    sc = SCENARIO.with_overrides(relocate_rate=0.05)
    world, team = _team(sc)
    reach = SCENARIO.robot_types["forager"].camera.range + 0.3  # type: ignore[union-attr]
    checked = 0
    # Each (robot, item) that knew a place an item was relocated from: the
    # old place, the new one and the object as the robot's model held it.
    stale: dict[tuple[str, str], tuple[tuple[float, float], tuple[float, float], object]] = {}
    while world.now < 60.0:
        team.step()
        for e in world.take_events():
            m = RELOCATE.fullmatch(e)
            if m is None:
                continue
            old = (float(m.group(2)), float(m.group(3)))
            new = (float(m.group(4)), float(m.group(5)))
            for rid, member in team.members.items():
                obj = member.modeler.view.snapshot().get(m.group(1))
                if obj is not None:
                    stale[(rid, m.group(1))] = (old, new, obj)
        for (rid, item), (old, new, obj) in list(stale.items()):
            now_obj = team.members[rid].modeler.view.snapshot().get(item)
            here = world.true_position(rid)
            near = min(math.dist(here, old), math.dist(here, new)) <= reach
            if now_obj is obj:
                continue
            # Changed (forgotten or seen elsewhere): only once the robot was
            # near enough to see the old place or the new one.
            assert near, (rid, item, world.now)
            checked += 1
            del stale[(rid, item)]
    assert checked > 0 and stale  # some were updated, some still mislead at the end


def test_both_engines_agree_at_every_step_with_dynamic_items() -> None:
    sc = SCENARIO.with_overrides(relocate_rate=0.05, vanish_rate=0.02, seed=2)
    (fw, fast), (rw, ref) = (_team(sc, e) for e in ENGINES)
    seen = 0
    for k in range(round(12.0 / sc.dt)):
        assert fast.step() == ref.step(), k
        events = fw.take_events()
        assert events == rw.take_events(), k
        seen += sum(1 for e in events if e.startswith(("relocate ", "vanish ")))
        assert fw.snapshot() == rw.snapshot(), k
        for rid in fast.members:
            assert list(fast.members[rid].modeler.view.snapshot().serial()) == list(
                ref.members[rid].modeler.view.snapshot().serial()), (k, rid)
    assert seen > 0


@pytest.mark.parametrize(("name", "value", "message"), [
    ("relocate_rate", -0.1, "relocate_rate must be a number in [0, 100]"),
    ("vanish_rate", math.nan, "vanish_rate must be a number in [0, 100]"),
    ("vanish_rate", 1000.0, "vanish_rate must be a number in [0, 100]"),
])
def test_bad_rates_are_refused(name: str, value: float, message: str) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        SCENARIO.with_overrides(**{name: value})
