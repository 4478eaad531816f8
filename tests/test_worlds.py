"""One World interface over the three worlds; perception interpreted once; the
camera's field of view in one unit; layout checked without the simulator; one
trace digest."""

from __future__ import annotations

import hashlib
import json
import math
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mapfocus.errors import MapFocusError
from mapfocus.lang.scenario import (
    ArenaSpec,
    ItemsSpec,
    RobotEntry,
    RobotType,
    Scenario,
    TeamSpec,
    load_scenario,
    load_scenario_text,
)
from mapfocus.lang.validate import validate_paths
from mapfocus.model import layout
from mapfocus.model.messages import Message
from mapfocus.model.modeler import Delete, Upsert
from mapfocus.model.perception import (
    Camera,
    CameraSpec,
    Frame,
    RangeScanners,
    Scan,
    Sighting,
)
from mapfocus.model.space import Point
from mapfocus.model.world import Delivery, SensingRobot, World
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.adapter import RobotAdapter
from mapfocus.sim.demo import Arena, DemoWorld
from mapfocus.sim.kinematic import HomeArea, RobotSpec, ScriptedWorld
from mapfocus.sim.run import run_scenario
from mapfocus.sim.trace import TraceDigest, trace_line, trace_sha256
from mapfocus.sim.world import SimWorld

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "foraging.yaml"


def _sim() -> SimWorld:
    return SimWorld(load_scenario(SCENARIO).with_overrides(robots=3, items=2))


def _kinematic() -> ScriptedWorld:
    return ScriptedWorld(items={"i0": (3.0, 3.0)}, dt=0.05,
                         robots=[RobotSpec("r2", (6, 5)), RobotSpec("r1", (5, 5))])


def _demo() -> DemoWorld:
    return DemoWorld(Arena.random(seed=2), seed=2)


WORLDS: dict[str, Callable[[], Any]] = {"sim": _sim, "kinematic": _kinematic, "demo": _demo}


# -- the World protocol --------------------------------------------------------------------
@pytest.mark.parametrize("kind", sorted(WORLDS))
def test_every_world_is_a_world_with_robots_by_id_and_a_clock_that_steps(kind: str) -> None:
    world = WORLDS[kind]()
    assert isinstance(world, World)
    ids = [r.robot_id for r in world.robots]
    assert ids == sorted(ids) and len(set(ids)) == len(ids) >= 1
    for rid in ids:
        robot = world.robot(rid)
        assert robot is world.robots[ids.index(rid)] and isinstance(robot, SensingRobot)
        assert robot.state().robot_id == rid
        assert [s.name for s in robot.sensors()] == ["camera", "range", "radio"]
        assert isinstance(robot.sensors()[0], Camera)
        assert isinstance(robot.sensors()[1], RangeScanners)
    with pytest.raises(KeyError):
        world.robot("nobody")
    assert world.now == 0.0
    world.step()
    world.step(world.now)  # as a runtime steps it: at its own time
    period = world.period
    assert world.now == pytest.approx(2 * period)
    assert world.robots[0].now() == world.now
    with pytest.raises(ValueError, match="stepped at"):
        world.step(world.now + 10 * period)


@pytest.mark.parametrize("kind", ["kinematic", "sim"])
def test_the_worlds_a_team_drives_have_robot_adapters(kind: str) -> None:
    assert all(isinstance(r, RobotAdapter) for r in WORLDS[kind]().robots)


def test_the_demo_robot_senses_but_takes_no_commands() -> None:
    (r1,) = _demo().robots
    assert isinstance(r1, SensingRobot) and not isinstance(r1, RobotAdapter)


def test_both_simulated_worlds_record_deliveries_alike() -> None:
    kin = ScriptedWorld(home=HomeArea.corner(2.0), items={"i0": (1.0, 1.0)},
                        robots=[RobotSpec("r1", (1.0, 1.0))])
    assert kin.robot("r1").grip()
    kin.robot("r1").release()
    kin.step()
    sim = SimWorld(Scenario("d", robot_types={"bot": RobotType("bot")},
                            team=TeamSpec(members=(RobotEntry("r0", "bot", (1.0, 1.0), 0.0),
                                                   RobotEntry("r1", "bot", (0.5, 1.6), 0.0))),
                            items=ItemsSpec(positions=((1.25, 1.0),))))
    assert sim.robot("r0").grip()
    sim.robot("r0").send(Message("confirm", "r0", "r1", {"call": "r0/1", "concerns": "i0"}))
    for _ in range(3):
        sim.step()
    sim.robot("r1").send(Message("heartbeat", "r1", "r0", {"call": "r0/1"}))
    sim.step()
    sim.robot("r0").release()
    assert kin.delivered == [Delivery("i0", "r1", 0.0)]
    assert sim.delivered == [Delivery("i0", "r0", sim.now)]
    assert kin.delivered[0].event in kin.trace()[-1].events
    assert sim.delivered[0].event in sim.take_events()


# -- perception: one interpretation --------------------------------------------------------
_coord = st.floats(-5, 5, allow_nan=False)
_points = st.builds(Point, _coord, _coord)


@given(pose=_points, heading=st.floats(-math.pi, math.pi),
       fov=st.one_of(st.none(), st.floats(0.1, 2 * math.pi)),
       objects=st.lists(st.tuples(st.sampled_from(["item", "robot", "home"]), _points,
                                  st.booleans()), max_size=12))
def test_the_camera_upserts_what_it_sees_and_forgets_only_what_it_should_see(
        pose: Point, heading: float, fov: float | None,
        objects: list[tuple[str, Point, bool]]) -> None:
    spec = CameraSpec(range=3.0, fov=fov, forget=("item", "robot"))
    model = {f"o{k}": WorldObject(f"o{k}", t, p) for k, (t, p, _) in enumerate(objects)}
    seen = tuple(Sighting(o.type, o.id, o.location) for k, o in enumerate(model.values())
                 if objects[k][2])
    frame = Frame(pose, heading, seen)
    ops = Camera(spec, lambda t: frame).interpret(frame, Snapshot(model, 1), 2.5)
    upserts = [op.obj for op in ops if isinstance(op, Upsert)]
    assert [o.id for o in upserts] == [s.id for s in seen]
    assert all(o.source == "sensor:camera" and o.timestamp == 2.5 for o in upserts)
    deleted = {op.object_id for op in ops if isinstance(op, Delete)}
    shown = {s.id for s in seen}
    assert deleted == {oid for oid, o in model.items() if o.type in spec.forget
                       and oid not in shown and spec.sees(pose, heading, o.location)}


def test_the_camera_forgets_by_the_worlds_own_view_when_given_one() -> None:
    frame = Frame(Point(0, 0), 0.0, ())
    model = {"i1": WorldObject("i1", "item", Point(1, 0))}
    blind = Camera(CameraSpec(), lambda t: frame, view=lambda pose, heading, where: False)
    assert blind.interpret(frame, Snapshot(model, 1), 0.0) == []
    assert Camera(CameraSpec(), lambda t: frame).interpret(frame, Snapshot(model, 1), 0.0) == [
        Delete("i1", missing_ok=True)]


def test_range_rays_become_obstacles_at_the_hit_and_misses_clear_them() -> None:
    ring = RangeScanners("r1", lambda t: None, period=0.05, radius=0.2)
    scan = Scan(Point(1, 1), ((0.0, 0.3), (math.pi / 2, math.inf), (math.pi, math.inf)))
    model = {"r1:range1": WorldObject("r1:range1", "obstacle", Point(1, 1.5))}
    ops = ring.interpret(scan, Snapshot(model, 1), 1.0)
    assert ops[1:] == [Delete("r1:range1", missing_ok=True)]  # range2 had no object
    (hit,) = [op.obj for op in ops if isinstance(op, Upsert)]
    assert (hit.id, hit.type, hit.source) == ("r1:range0", "obstacle", "sensor:range")
    assert (hit.location.x, hit.location.y) == pytest.approx((1.5, 1.0))  # type: ignore[union-attr]


def test_recognised_robots_are_upserted_as_robots() -> None:
    ring = RangeScanners("r1", lambda t: None, period=0.02)
    ops = ring.interpret((Sighting("robot", "r2", Point(1, 2)),), Snapshot({}, 0), 0.5)
    assert ops == [Upsert(WorldObject("r2", "robot", Point(1, 2), timestamp=0.5,
                                      source="sensor:range"))]


# -- the camera's field of view: degrees in files, radians inside ---------------------------
def test_a_scenario_file_says_degrees_and_the_library_holds_radians(tmp_path: Path) -> None:
    text = SCENARIO.read_text().replace("fov: 120", "fov: 90")
    assert text != SCENARIO.read_text()
    path = tmp_path / "narrow.yaml"
    sc = load_scenario_text(text.replace("../rules/", f"{ROOT}/rules/"), str(path))
    camera = sc.robot_types["forager"].camera
    assert camera.fov == math.radians(90)
    assert RobotType("bot").camera.fov == math.radians(120)  # the file's default, in radians
    result = run_scenario(sc.with_overrides(robots=1, items=1), out_dir=tmp_path,
                          time_limit=0.05)
    header = json.loads((tmp_path / "trace.jsonl").read_text().splitlines()[0])
    assert [r["camera_fov"] for r in header["robots"]] == [90.0]  # the trace keeps degrees
    assert result.steps == 1


@given(st.integers(1, 360_000))
def test_the_degrees_a_file_wrote_come_back_exactly(milli: int) -> None:
    degrees = milli / 1000
    assert CameraSpec(fov=math.radians(degrees)).fov_degrees == degrees


def test_a_camera_that_sees_all_round_has_360_degrees() -> None:
    assert CameraSpec(fov=None).fov_degrees == 360.0
    assert CameraSpec(fov=None).sees(Point(0, 0), 0.0, Point(-2, 0))
    assert not CameraSpec(fov=math.radians(90)).sees(Point(0, 0), 0.0, Point(-2, 0))


# -- layout, without the simulator ---------------------------------------------------------
def _crowd(size: int = 50) -> Scenario:
    return Scenario("crowd", robot_types={"bot": RobotType("bot", radius=1.0)},
                    team=TeamSpec(size=size), arena=ArenaSpec(width=5, height=5))


def test_the_layout_is_the_one_the_simulator_uses() -> None:
    sc = load_scenario(SCENARIO).with_overrides(robots=5, items=7, seed=11)
    plan = layout.plan(sc)
    world = SimWorld(sc)
    assert {i: (x, y) for i, (x, y, _) in world.item_states().items()} == pytest.approx(
        plan.items)
    for rid, (x, y, heading, _) in world.robot_states().items():
        (px, py), ph = plan.starts[rid]
        assert (x, y, heading) == pytest.approx((px, py, ph))
    assert layout.plan(sc) == plan  # seeded


def test_a_team_that_does_not_fit_is_a_library_error() -> None:
    problem = layout.check(_crowd())
    assert isinstance(problem, layout.LayoutError) and isinstance(problem, MapFocusError)
    assert (problem.part, problem.reason) == ("robots", "cannot place 50 robots in the arena")
    assert layout.check(_crowd(size=2)) is None
    assert layout.check(load_scenario(SCENARIO)) is None
    items = Scenario("items", robot_types={"bot": RobotType("bot")},
                     items=ItemsSpec(count=100, radius=0.4))
    assert getattr(layout.check(items), "part", None) == "items"


CROWDED = """version: 1
kind: scenario
name: crowded
rules: {rules}
arena: {{size: [5, 5]}}
items: {{count: 2}}
robot_types:
  big: {{radius: 1.0}}
team:
  size: 40
"""


def test_validate_reports_a_team_that_cannot_fit_at_its_size(tmp_path: Path) -> None:
    (tmp_path / "crowded.yaml").write_text(CROWDED.format(rules=ROOT / "rules/foraging.yaml"))
    report = validate_paths([str(tmp_path)])
    assert not report.ok
    (d,) = report.errors
    assert (d.code, d.mark.line, d.mark.col) == ("robots-do-not-fit", 10, 9)
    assert d.format().startswith(f"{tmp_path / 'crowded.yaml'}:10:9: error[robots-do-not-fit]:")
    assert "cannot place 40 robots" in d.message
    assert validate_paths([str(SCENARIO)]).ok


@pytest.mark.slow
def test_validate_and_layout_never_load_the_simulator(tmp_path: Path) -> None:
    (tmp_path / "crowded.yaml").write_text(CROWDED.format(rules=ROOT / "rules/foraging.yaml"))
    code = ("import sys; from mapfocus.lang.validate import validate_paths; "
            f"r = validate_paths([{str(tmp_path)!r}, 'scenarios']); "
            "print(r.ok, len(r.errors), sorted(m for m in sys.modules "
            "if m == 'pymunk' or m.startswith('mapfocus.sim')))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True, timeout=120).stdout.strip()
    assert out == "False 1 []"


@pytest.mark.slow
def test_the_simulators_sensors_do_not_need_the_kinematic_backend() -> None:
    code = ("import sys, mapfocus.sim.sensors, mapfocus.sim.world; "
            "print('mapfocus.sim.kinematic' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True, timeout=120).stdout.strip()
    assert out == "False"


# -- one trace digest ----------------------------------------------------------------------
def test_the_trace_digest_is_the_sha256_of_the_lines_as_written() -> None:
    lines = [trace_line({"type": "header", "x": 0.1}), trace_line({"b": [1, None], "a": "é"})]
    expected = hashlib.sha256("".join(line + "\n" for line in lines).encode()).hexdigest()
    assert trace_sha256(lines) == expected
    digest = TraceDigest()
    for line in lines:
        digest.add(line)
    assert digest.hexdigest() == expected
    assert lines[1] == '{"a":"\\u00e9","b":[1,null]}'  # sorted keys, ASCII, no spaces


def test_the_kinematic_trace_digest_is_the_same_function() -> None:
    world = _kinematic()
    world.robot("r1").drive(0.3, 0.1)
    world.run(5)
    assert world.trace_sha256() == trace_sha256(rec.line() for rec in world.trace())
    assert world.trace_sha256() != ScriptedWorld(robots=[RobotSpec("r1", (5, 5))]).trace_sha256()
