"""Capabilities, observable teammates, games with players, and the EveryWhere trap (issue 11).

* A robot type may lack a gripper or a camera (``gripper: none``,
  ``camera: none``); ``mapfocus validate`` reports a behaviour its rules can
  run that uses an action needing it (``missing-capability``, located at the
  device's ``none``), and the simulator counts a refused catch.
* Sensed robot objects carry their ``robot_type`` and ``capabilities``.
* ``choose:`` takes a ``players`` filter and a utility expression.
* A geometric metric on a type located EveryWhere warns ``metric-never-local``.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.errors import ConfigError
from mapfocus.lang.manifests import ActionRegistry
from mapfocus.lang.rules import check_rules, load_rules, load_rules_text
from mapfocus.lang.scenario import (
    GripperSpec,
    ItemsSpec,
    RobotEntry,
    RobotType,
    Scenario,
    TeamSpec,
    check_scenario,
    load_scenario_text,
)
from mapfocus.lang.validate import validate_paths
from mapfocus.model.messages import Message
from mapfocus.model.perception import teammate_attributes
from mapfocus.model.worldmodel import Snapshot
from mapfocus.robot.team import Team
from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld
from mapfocus.sim.sensors import RadioSensor, camera_frame
from mapfocus.sim.world import SimWorld

ROOT = Path(__file__).resolve().parents[1]
RULES = (ROOT / "rules" / "foraging.yaml").as_posix()
BEHAVIOURS = (ROOT / "behaviours" / "foraging.yaml").as_posix()

SCENARIO = f"""\
version: 1
kind: scenario
name: mixed
rules: {RULES}
robot_types:
  carrier: {{}}
  scout:
    rules: scout-rules.yaml
    sensors:
      gripper: none
team: {{mix: [carrier, scout], size: 2}}
"""
SCOUT_RULES = f"""\
version: 1
kind: rules
imports: [{BEHAVIOURS}]
selector:
  initial: searching
  states:
    searching:
      rules:
        - {{run: %s}}
"""


def _diagnostics(tmp_path: Path, scout_runs: str, scenario: str = SCENARIO) -> list[str]:
    (tmp_path / "scout-rules.yaml").write_text(SCOUT_RULES % scout_runs)
    (tmp_path / "s.yaml").write_text(scenario)
    sink = Diagnostics()
    check_scenario(tmp_path / "s.yaml", sink)
    return [d.format().replace(tmp_path.as_posix() + "/", "") for d in sink.sorted()]


# -- capabilities in the scenario ------------------------------------------------------------
def test_a_robot_type_may_have_no_gripper_or_no_camera(tmp_path: Path) -> None:
    (tmp_path / "scout-rules.yaml").write_text(SCOUT_RULES % "Wander")
    sc = load_scenario_text(SCENARIO.replace("gripper: none", "gripper: none\n      camera: none"),
                            name=(tmp_path / "s.yaml").as_posix())
    scout, carrier = sc.robot_types["scout"], sc.robot_types["carrier"]
    assert scout.gripper is None and scout.camera is None and scout.capabilities == ()
    assert carrier.capabilities == ("camera", "gripper")
    assert RobotType("r", camera=None).capabilities == ("gripper",)


def test_a_device_is_a_mapping_or_none(tmp_path: Path) -> None:
    text = SCENARIO.replace("rules: scout-rules.yaml\n    ", "").replace(
        "gripper: none", "gripper: nothing")
    with pytest.raises(ConfigError) as err:
        load_scenario_text(text, name=(tmp_path / "s.yaml").as_posix())
    (d,) = err.value.diagnostics
    assert (d.code, d.mark.line, d.key_path) == ("type", 9, "robot_types.scout.sensors.gripper")
    assert "'none' for a robot type without a gripper" in d.message


def test_actions_declare_what_they_require() -> None:
    reg = ActionRegistry.with_builtins()
    assert reg.manifest("catch_item").requires == ("gripper",)
    assert reg.manifest("release_item").requires == ("gripper",)
    assert reg.manifest("enter_home").requires == ("camera", "gripper")
    assert reg.manifest("move_to_home").requires == ("camera",)
    assert reg.manifest("wander").requires == ()


def test_a_gripperless_type_running_rules_that_catch_is_a_located_error(
        tmp_path: Path) -> None:
    assert _diagnostics(tmp_path, "GET-ITEM") == [
        "s.yaml:10:16: error[missing-capability]: robot type 'scout' has no gripper, but its "
        "rules run actions that need one: 'catch_item' (in behaviour 'GET-ITEM', through "
        "'CatchItem') (at robot_types.scout.sensors.gripper); give 'scout' a gripper, or let "
        "it run rules whose behaviours need no gripper"]


def test_a_gripperless_type_whose_rules_only_wander_is_valid(tmp_path: Path) -> None:
    assert _diagnostics(tmp_path, "Wander") == []


def test_a_cameraless_type_cannot_go_home(tmp_path: Path) -> None:
    scenario = SCENARIO.replace("gripper: none", "camera: none")
    (line,) = _diagnostics(tmp_path, "BRING-ITEM-TO-HOME, role: leader", scenario)
    assert line.startswith("s.yaml:10:15: error[missing-capability]: robot type 'scout' has "
                           "no camera")
    assert "'enter_home' (in behaviour 'BRING-ITEM-TO-HOME', through 'EnterHomeArea'); " \
           "'move_to_home' (in behaviour 'BRING-ITEM-TO-HOME', through 'GoToHome')" in line


def test_validate_reports_missing_capabilities(tmp_path: Path) -> None:
    _diagnostics(tmp_path, "GET-ITEM")
    report = validate_paths([tmp_path / "s.yaml"])
    assert [d.code for d in report.diagnostics] == ["missing-capability"]


def _sim(robot_types: dict[str, RobotType], members: tuple[RobotEntry, ...],
         items: tuple[tuple[float, float], ...] = ((3.3, 3.0),)) -> SimWorld:
    return SimWorld(Scenario("caps", robot_types=robot_types,
                             items=ItemsSpec(count=len(items), positions=items),
                             team=TeamSpec(size=len(members), members=members)))


def test_a_gripperless_scouts_refused_catch_is_counted_once_per_attempt() -> None:
    world = _sim({"scout": RobotType("scout", gripper=None)},
                 (RobotEntry("s0", "scout", (3.0, 3.0), 0.0),))
    scout = world.robot("s0")
    assert not scout.grip() and not scout.grip()   # one attempt over two calls
    world.step()
    assert not scout.grip()                       # the attempt goes on
    assert world.violations == 1 and scout.state().held_item is None
    world.step()
    world.step()                                  # a step without trying
    assert not scout.grip()
    assert world.violations == 2
    assert world.take_events().count("refuse grip s0 (no gripper)") == 2
    # The same robot with a gripper catches the item, with no refusal.
    world = _sim({"scout": RobotType("scout", gripper=GripperSpec())},
                 (RobotEntry("s0", "scout", (3.0, 3.0), 0.0),))
    assert world.robot("s0").grip() and world.violations == 0


def test_a_robot_without_camera_has_no_camera_sensor() -> None:
    world = _sim({"blind": RobotType("blind", camera=None), "bot": RobotType("bot")},
                 (RobotEntry("b0", "blind", (2.0, 2.0), 0.0),
                  RobotEntry("r0", "bot", (5.0, 5.0), 0.0)))
    assert [s.name for s in world.robot("b0").sensors()] == ["range", "radio"]
    assert next(s.name for s in world.robot("r0").sensors()) == "camera"


# -- observable teammates --------------------------------------------------------------------
def test_sensed_robots_carry_their_type_and_capabilities() -> None:
    world = _sim({"carrier": RobotType("carrier"), "scout": RobotType("scout", gripper=None)},
                 (RobotEntry("c0", "carrier", (2.0, 2.0), 0.0),
                  RobotEntry("s0", "scout", (3.0, 2.0), math.pi)))
    seen = {s.id: s.attributes for s in camera_frame(world.robot("c0")).seen}
    assert seen["s0"]["robot_type"] == "scout" and seen["s0"]["capabilities"] == "camera"
    seen = {s.id: s.attributes for s in camera_frame(world.robot("s0")).seen}
    assert seen["c0"]["capabilities"] == "camera gripper"
    # A message's beacon places its sender with the same attributes.
    radio = RadioSensor(world.robot("c0"), world.dt)
    ops = radio.interpret((Message("hello", "s0", None, {"position": (3.0, 2.0)}),),
                          Snapshot({}, 0), 0.0)
    (told,) = [op.obj for op in ops if getattr(op, "obj", None) is not None
               and op.obj.type == "robot"]
    assert told.attributes == {"robot_type": "scout", "capabilities": "camera"}


def test_the_robot_type_declares_the_teammate_attributes() -> None:
    rules = load_rules(ROOT / "rules" / "foraging.yaml")
    attributes = rules.types.object_types["robot"].attributes
    assert attributes["robot_type"].kind == "str" and attributes["capabilities"].kind == "str"
    assert teammate_attributes(None, ()) == {"robot_type": None, "capabilities": ""}


def test_conditions_test_capabilities_with_has() -> None:
    rules = load_rules_text(f"""\
version: 1
kind: rules
imports: [{BEHAVIOURS}]
conditions:
  grippers_near: "any robot where has(capabilities, 'gripper') and robot_type != 'scout'"
""")
    assert "grippers_near" in rules.conditions


# -- games with players and utility expressions ----------------------------------------------
GAME = f"""\
version: 1
kind: rules
imports: [{(ROOT / "rules" / "focus.yaml").as_posix()}, {BEHAVIOURS}]
selector:
  initial: searching
  states:
    searching:
      rules:
        - run: GET-ITEM
          choose:
%s            options: {{type: item}}
            utility: %s
        - {{run: Wander}}
"""


def _first_choices(players: str, utility: str) -> list[str]:
    """What carrier c0 runs, once it has seen scout s1: s1 is nearer the item."""
    rules = load_rules_text(GAME % (players, utility))
    world = ScriptedWorld(items={"i0": (4.0, 5.0)}, seed=1, robots=[
        RobotSpec("c0", (2.0, 5.0), robot_type="carrier"),
        RobotSpec("s1", (3.5, 5.0), robot_type="scout", capabilities=("camera",))])
    team = Team.build(rules, world, seed=1)
    team.record = True
    team.run(8)
    return [d.key for _, rid, d in team.decisions if rid == "c0"]


@pytest.mark.parametrize("utility", ["{closer: location}", '"-dist(x, y, outer.x, outer.y)"'])
def test_a_player_filter_keeps_non_carriers_out_of_the_game(utility: str) -> None:
    # Without a filter the scout, nearer the item, takes it in the carrier's game.
    assert _first_choices("", utility)[-1] == "Wander"
    only_carriers = '            players: robot where robot_type == "carrier"\n'
    assert _first_choices(only_carriers, utility)[-1] == "GET-ITEM"


def test_choose_players_and_utility_are_checked(tmp_path: Path) -> None:
    path = tmp_path / "r.yaml"
    path.write_text(GAME % ('            players: robot where robot_tipe == "carrier"\n',
                            '"held_by"'))
    sink = Diagnostics()
    check_rules(path, sink)
    assert [(d.code, d.mark.line, d.mark.col) for d in sink.sorted()] == [
        ("cond-unknown-attribute", 11, 34), ("choose-utility", 13, 22)]
    assert "a utility is a number, but this expression is an id" in sink.sorted()[1].message
    path.write_text(GAME % ("            players: carriers\n", '"-dist(x, y, outer.xx, y)"'))
    sink = Diagnostics()
    check_rules(path, sink)
    assert [(d.code, d.mark.line, d.mark.col) for d in sink.sorted()] == [
        ("choose-players", 11, 22), ("cond-unknown-attribute", 13, 41)]


# -- the EveryWhere trap ---------------------------------------------------------------------
@pytest.mark.parametrize("metric", ["{radius: 3}", "{all: [ttl: 10, fov: {angle: 90, range: 3}]}"])
def test_a_geometric_metric_on_everywhere_objects_warns(tmp_path: Path, metric: str) -> None:
    path = tmp_path / "r.yaml"
    path.write_text(f"version: 1\nkind: rules\nfocus:\n  metrics:\n"
                    f"    communication: {metric}\n    item: {{radius: 2}}\n")
    sink = Diagnostics()
    rules = check_rules(path, sink)
    assert rules is not None  # a warning: the file is valid
    (d,) = sink.items
    assert (d.severity, d.code, d.mark.line) == ("warning", "metric-never-local", 5)
    assert "concerns_within" in (d.hint or "") and "attribute: sender" in (d.hint or "")


def test_the_shipped_files_do_not_fall_into_the_trap() -> None:
    report = validate_paths([ROOT / "rules", ROOT / "behaviours", ROOT / "scenarios"])
    assert [d for d in report.diagnostics if d.code == "metric-never-local"] == []


def test_a_plugin_action_declares_its_requirements() -> None:
    reg = ActionRegistry()

    @reg.register
    class Weld:
        """Weld the item I hold to the floor."""

        primitive = "weld"
        requires = ("gripper",)

    assert reg.manifest("weld").requires == ("gripper",)


def test_has_tests_one_word_of_a_list() -> None:
    from mapfocus.lang.conditions import MapView, compile_condition
    from mapfocus.lang.rules import builtin_types
    from mapfocus.model.robotstate import RobotState
    from mapfocus.model.space import Point
    from mapfocus.model.worldobject import WorldObject

    sink = Diagnostics()
    cond = compile_condition("any robot where has(capabilities, 'gripper')",
                             origin=Mark("c.yaml"), types=builtin_types(), diagnostics=sink)
    assert cond is not None and not sink.items
    mate = WorldObject("r2", "robot", Point(1, 0), teammate_attributes("scout", ("camera",)))
    carrier = WorldObject("r3", "robot", Point(2, 0),
                          teammate_attributes("carrier", ("camera", "gripper")))
    me = RobotState("r1", Point(0, 0))
    assert not cond.test(MapView([mate], me)) and cond.test(MapView([mate, carrier], me))


def test_a_gripperless_scout_running_get_item_is_refused_and_counted() -> None:
    # What validate forbids, forced past it: the world itself refuses the catch.
    rules = load_rules_text(SCOUT_RULES % "GET-ITEM")
    world = _sim({"scout": RobotType("scout", gripper=None)},
                 (RobotEntry("s0", "scout", (2.8, 3.0), 0.0),))
    team = Team.build(rules, world, seed=1)
    team.run(200)
    assert world.violations >= 1 and world.robot("s0").held is None
    assert world.delivered == []
