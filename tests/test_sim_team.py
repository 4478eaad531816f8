"""Whole teams on the simulator: parallel sensing, and a protocol that survives a real radio."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

from mapfocus.lang.scenario import (
    CameraSpec,
    ItemsSpec,
    RobotEntry,
    RobotType,
    Scenario,
    TeamSpec,
    load_scenario,
)
from mapfocus.model.modeler import WorldModeler
from mapfocus.robot.team import Team, TeamOptions
from mapfocus.runtime.simulated import SimulatedRuntime
from mapfocus.sim.run import load_team_rules
from mapfocus.sim.world import SimWorld

SCENARIO = "scenarios/foraging.yaml"


def team_of(sc: Scenario) -> tuple[SimWorld, Team[SimWorld]]:
    world = SimWorld(sc)
    return world, Team.build(load_team_rules(sc), world, seed=sc.seed)


def run_until(world: SimWorld, team: Team[SimWorld], done: Callable[[], bool],
              limit: float) -> bool:
    while world.now < limit:
        team.step()
        if done():
            return True
    return False


def sent(world: SimWorld, team: Team[SimWorld], seconds: float) -> list[str]:
    events: list[str] = []
    end = world.now + seconds
    while world.now < end:
        team.step()
        events += world.take_events()
    return events


def test_a_slow_camera_never_delays_the_range_scanners() -> None:
    bot = RobotType("bot", camera=CameraSpec(period=0.2, latency=0.35))
    sc = Scenario("p", robot_types={"bot": bot},
                  team=TeamSpec(members=(RobotEntry("r0", "bot", (5.0, 5.0)),
                                         RobotEntry("r1", "bot", (5.5, 5.0)))),
                  items=ItemsSpec(count=0))
    world = SimWorld(sc)
    rt = SimulatedRuntime(WorldModeler(), world.robot("r0").sensors())
    for _ in range(20):
        rt.run_until(world.now + world.dt)
        world.step()
    applies = [(e.time, e.name) for e in rt.trace if e.kind == "apply"]
    range_times = [t for t, name in applies if name == "range"]
    camera_times = [t for t, name in applies if name == "camera"]
    assert range_times == [round(0.05 * k, 9) for k in range(len(range_times))]
    assert len(range_times) >= 19
    # The camera is busy 0.35 s per frame: its 0.2 s acquisitions drop, it
    # applies every 0.4 s, 0.35 s after each acquisition.
    assert camera_times[:2] == [0.35, 0.75]


def _two_robots(**radio: object) -> Scenario:
    sc = load_scenario(SCENARIO)
    return dataclasses.replace(
        sc, radio=dataclasses.replace(sc.radio, **radio),  # type: ignore[arg-type]
        items=ItemsSpec(positions=((5.3, 5.0),)),
        team=TeamSpec(members=(RobotEntry("r0", "forager", (5.0, 5.0), 0.0),
                               RobotEntry("r1", "forager", (3.0, 5.0), 0.0))))


def test_a_caller_nobody_answers_calls_again() -> None:
    world, team = team_of(_two_robots())
    world.fail("r1")  # the only mate is gone: nobody will ever answer
    events = sent(world, team, 60.0)
    calls = [e for e in events if e.startswith("send r0#") and " help_call " in e]
    assert len(calls) >= 3


def test_a_supporter_whose_leader_disappears_returns_to_searching() -> None:
    world, team = team_of(_two_robots())
    brain = team.members["r1"].brain
    assert run_until(world, team, lambda: brain.decide().key == "BRING-ITEM-TO-HOME@supporter"
                     and team.members["r1"].ctx.partner == "r0", 60.0)
    world.fail("r0")
    t0 = world.now
    assert run_until(world, team, lambda: brain.decide().key == "GET-ITEM", t0 + 15.0)


def test_a_leader_whose_mate_is_already_near_waits_for_its_declaration() -> None:
    """Regression (issue 11): a mate that stands close when it is confirmed
    made the leader drive in the very step it sent the confirm, before the
    mate could have declared its support: the world refused the move. The
    leader now moves only once it has heard the mate's heartbeat."""
    sc = _two_robots()
    sc = dataclasses.replace(sc, team=TeamSpec(members=(
        RobotEntry("r0", "forager", (5.0, 5.0), 0.0),
        RobotEntry("r1", "forager", (5.0, 5.6), 0.0))))  # 0.6 m: near enough at once
    world, team = team_of(sc)
    events: list[str] = []
    while world.now < 40.0 and not any(e.startswith("send r0#") and " confirm " in e
                                       for e in events):
        team.step()
        events += world.take_events()
    assert any(" confirm to r1" in e for e in events), "no partnership formed"
    events += sent(world, team, 20.0)
    assert world.violations == 0, [e for e in events if e.startswith("refuse")]
    confirm = next(k for k, e in enumerate(events) if " confirm to r1" in e)
    beat = next(k for k, e in enumerate(events) if e.startswith("send r1#") and " heartbeat " in e)
    assert confirm < beat
    assert world.true_position("r0") != (5.0, 5.0)  # and it did carry the item off


def test_lossy_radio_still_brings_an_item_home() -> None:
    world, team = team_of(_two_robots(loss=0.3))
    assert run_until(world, team, lambda: bool(world.delivered), 400.0)
    assert world.violations <= 3


def test_bounded_computing_delays_each_decision_by_its_work() -> None:
    sc = load_scenario(SCENARIO).with_overrides(robots=1, items=1)
    moved = {}
    for rate in (None, 1.0):
        s = sc if rate is None else sc.with_overrides(compute_rate=rate)
        world, team = team_of(s)
        team.compute_rate = s.compute.rate
        start = world.true_position("r0")
        committed: list[float] = []
        while world.now < 1.0:
            committed += [world.now for _ in team.step()]
        moved[rate] = world.true_position("r0") != start
        if rate is not None:  # the first decision (work >= 1) is still in the making
            decision, done = team.pending["r0"]
            assert not committed and done == decision.work / rate >= 1.0
    assert moved[None] and not moved[1.0]  # idle until its first decision is done


def test_exempt_types_are_never_filtered() -> None:
    sc = load_scenario(SCENARIO).with_overrides(robots=2, items=6)
    sizes = {}
    for exempt in ((), ("item",)):
        world = SimWorld(sc)
        team = Team.build(load_team_rules(sc), world, seed=sc.seed,
                          options=TeamOptions(exempt=frozenset(exempt)))
        for _ in range(400):
            team.step()
        m = team.members["r0"]
        wm_items = {o.id for o in m.modeler.view.snapshot().values() if o.type == "item"}
        fm_items = {o.id for o in m.ctx.focused_map.of_type("item")}
        sizes[exempt] = (len(wm_items), len(fm_items))
        if exempt:
            assert fm_items == wm_items
    assert sizes[()][1] <= sizes[()][0]
