"""The fast engine against the reference (issue 12, point 4): the same semantics.

Two copies of one scenario run side by side in this process, one on each
engine (``SimWorld(..., engine=)`` and ``TeamOptions(engine=)``), stepped in
lockstep. After every physics step -- and so after every focus instant,
since a robot refocuses at most once per step -- they must agree exactly:

* the ground truth (every pose, velocity-driven position and held item, as
  the trace records it) and the events of the step;
* every robot's world model (version and objects) and focused map (objects
  in their order, version);
* every Selector decision (the whole record: state, behaviour, role, rule,
  conditions and the work counted);

and at the end the mission results. Team sizes 2, 4 and 10, focus on and
off, several seeds. Equality is exact (``==`` on floats): the fast paths
reorder no floating-point operation (see each fast path's docstring).
"""

from __future__ import annotations

import pytest

from mapfocus.lang.scenario import Scenario, load_scenario
from mapfocus.robot.team import ENGINES, Team, TeamOptions, check_engine
from mapfocus.sim.run import load_team_rules, run_scenario
from mapfocus.sim.world import SimWorld

SCENARIO = load_scenario("scenarios/foraging.yaml")


def _build(sc: Scenario, engine: str) -> tuple[SimWorld, Team[SimWorld]]:
    world = SimWorld(sc, engine=engine)
    team = Team.build(load_team_rules(sc), world, seed=sc.seed,
                      options=TeamOptions.for_scenario(sc, engine=engine))
    return world, team


def _robot_state(team: Team[SimWorld]) -> dict[str, object]:
    out: dict[str, object] = {}
    for rid, m in team.members.items():
        wm = m.modeler.view.snapshot()
        out[rid] = (wm.version, list(wm.serial()),
                    m.focuser.focused_map.version, list(m.focuser.focused_map))
    return out


def _lockstep(sc: Scenario, seconds: float) -> tuple[SimWorld, SimWorld]:
    """Run ``sc`` on both engines for ``seconds``, asserting agreement at every step."""
    fast_world, fast = _build(sc, "fast")
    ref_world, ref = _build(sc, "reference")
    steps = round(seconds / sc.dt)
    for k in range(steps):
        got, want = fast.step(), ref.step()
        where = f"step {k + 1} (t = {ref_world.now:.2f} s)"
        assert got == want, f"decisions differ at {where}"
        assert fast_world.take_events() == ref_world.take_events(), f"events differ at {where}"
        assert fast_world.snapshot() == ref_world.snapshot(), f"ground truth differs at {where}"
        assert _robot_state(fast) == _robot_state(ref), f"a robot's model differs at {where}"
        if ref_world.complete:
            break
    return fast_world, ref_world


@pytest.mark.slow
@pytest.mark.parametrize(("robots", "seconds"), [(2, 60.0), (4, 60.0), (10, 30.0)])
@pytest.mark.parametrize("focus", [True, False], ids=["focus-on", "focus-off"])
@pytest.mark.parametrize("seed", [1, 2])
def test_the_fast_engine_agrees_with_the_reference_at_every_step(
        robots: int, seconds: float, focus: bool, seed: int) -> None:
    sc = SCENARIO.with_overrides(robots=robots, seed=seed, focus=focus)
    fast, ref = _lockstep(sc, seconds)
    assert [d.item for d in fast.delivered] == [d.item for d in ref.delivered]
    assert fast.violations == ref.violations


@pytest.mark.slow
def test_a_mission_with_deliveries_agrees_to_its_end() -> None:
    # Two robots on three items near home: deliveries (grips, support, release
    # in the home area) happen within the run, and the mission completes.
    sc = SCENARIO.with_overrides(robots=2, items=3, seed=4)
    fast, ref = _lockstep(sc, 400.0)
    assert ref.delivered, "the case must reach a delivery to test one"
    assert [(d.item, d.robot, d.time) for d in fast.delivered] == \
        [(d.item, d.robot, d.time) for d in ref.delivered]


@pytest.mark.slow
def test_both_engines_give_one_trace_digest() -> None:
    sc = SCENARIO.with_overrides(robots=4, seed=3)
    digests = {e: run_scenario(sc, time_limit=40.0, engine=e).trace_sha256 for e in ENGINES}
    assert digests["fast"] == digests["reference"]


def test_an_unknown_engine_is_refused_with_the_choices() -> None:
    with pytest.raises(ValueError, match="choose one of fast, reference"):
        check_engine("turbo")
    with pytest.raises(ValueError, match="unknown engine 'turbo'"):
        TeamOptions(engine="turbo")


def test_a_run_freezes_its_heap_only_while_it_runs() -> None:
    import gc

    from mapfocus.sim.run import frozen_heap

    before = gc.get_freeze_count()
    with frozen_heap():
        assert gc.get_freeze_count() > before
    assert gc.get_freeze_count() == 0
    run_scenario(SCENARIO.with_overrides(robots=2, items=1), time_limit=1.0)
    assert gc.get_freeze_count() == 0  # a sweep worker keeps no run's objects frozen
