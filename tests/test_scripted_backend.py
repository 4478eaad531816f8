"""The scripted kinematic backend: kinematics, sensing, the radio, the gripper,
determinism, and its sensors feeding a World Modeler and a Map Focuser inside
the simulated runtime."""

from __future__ import annotations

import math

import pytest

from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.metrics import EverywhereMetric, Radius
from mapfocus.lang.rules import package_messages
from mapfocus.model.messages import Message
from mapfocus.model.modeler import Delete, SensorProcessor, Upsert, WorldModeler
from mapfocus.model.perception import HOME_ID, CameraSpec
from mapfocus.model.space import EVERYWHERE, Point, distance2d
from mapfocus.robot.adapter import RobotAdapter
from mapfocus.runtime.simulated import SimulatedRuntime
from mapfocus.sim.kinematic import (
    HomeArea,
    RadioModel,
    RangeSpec,
    RobotSpec,
    ScriptedRobot,
    ScriptedWorld,
)


def world_of(*robots: RobotSpec, items: dict[str, tuple[float, float]] | None = None,
             radio: RadioModel | None = None, seed: int = 0, dt: float = 0.1) -> ScriptedWorld:
    return ScriptedWorld(arena=(10, 10), home=HomeArea.corner(2.0), items=items or {},
                         robots=list(robots), dt=dt, seed=seed, radio=radio)


def test_a_scripted_robot_is_a_robot_adapter_with_sensor_processors() -> None:
    world = world_of(RobotSpec("r1", (5, 5)))
    r1 = world.robot("r1")
    assert isinstance(r1, RobotAdapter)
    assert [s.name for s in r1.sensors()] == ["camera", "range", "radio"]
    assert all(isinstance(s, SensorProcessor) for s in r1.sensors())


# -- kinematics ------------------------------------------------------------------------------
def test_velocity_is_capped_at_the_robots_speed_limit_keeping_direction() -> None:
    world = world_of(RobotSpec("r1", (5, 5), max_speed=1.0), RobotSpec("r2", (2, 2)))
    world.robot("r1").drive(3.0, 4.0)  # 5 m/s asked
    world.robot("r2").drive(0.1, 0.0)  # under the limit: as asked
    world.step()
    p = world.position("r1")
    assert (p.x, p.y) == pytest.approx((5.06, 5.08))  # 1 m/s * 0.1 s along (0.6, 0.8)
    assert world.position("r2").x == pytest.approx(2.01)
    assert world.robot("r1").state().heading == pytest.approx(math.atan2(4, 3))


def test_walls_clamp_positions_and_heading_stays_when_stopped() -> None:
    world = world_of(RobotSpec("r1", (9.9, 0.2), max_speed=2.0))
    r1 = world.robot("r1")
    r1.drive(2.0, -2.0)
    world.run(10)
    assert r1.state().pose == Point(10.0, 0.0)
    heading = r1.state().heading
    r1.drive(0.0, 0.0)
    world.step()
    assert r1.state().heading == heading
    r1.max_speed = 0.0  # e.g. the simulator holds an unsupported carrier
    r1.drive(-1.0, 0.0)
    world.step()
    assert r1.state().pose == Point(10.0, 0.0)


def test_time_is_ticks_times_dt_and_a_runtime_must_step_in_time() -> None:
    world = world_of(RobotSpec("r1", (1, 1)), dt=0.05)
    world.run(7)
    assert (world.tick, world.now, world.robot("r1").now()) == (7, 7 * 0.05, 7 * 0.05)
    with pytest.raises(ValueError, match="stepped at"):
        world.step(1.0)


def test_bad_configurations_are_refused() -> None:
    with pytest.raises(ValueError, match="unique"):
        world_of(RobotSpec("r1", (1, 1)), RobotSpec("r1", (2, 2)))
    with pytest.raises(ValueError, match="twice"):
        world_of(RobotSpec("r1", (1, 1)), items={"r1": (2, 2)})
    with pytest.raises(ValueError):
        RadioModel(loss=1.5)
    with pytest.raises(ValueError):
        RadioModel(latency_ticks=0)
    with pytest.raises(ValueError):
        world_of(RobotSpec("r1", (1, 1))).robot("r1").drive(math.nan, 0)


# -- sensing ---------------------------------------------------------------------------------
def read_camera(robot: ScriptedRobot) -> dict[str, str]:
    frame = robot.sensors()[0].read(robot.now())
    return {s.id: s.type for s in frame.seen}


def test_the_camera_sees_items_robots_and_home_within_range_and_field_of_view() -> None:
    cam = CameraSpec(range=3.0, fov=math.radians(90))
    world = world_of(RobotSpec("r1", (5, 5), camera=cam), RobotSpec("r2", (6, 5.5)),
                     RobotSpec("r3", (3, 5)),
                     items={"ahead": (7.9, 5), "too-far": (8.1, 5), "behind": (4, 5),
                            "edge": (6, 6)})
    # Heading 0 (east): 45 deg either side.
    assert read_camera(world.robot("r1")) == {"ahead": "item", "edge": "item", "r2": "robot"}
    world.robot("r1").drive(-0.1, 0.0)  # turn west
    world.step()
    assert read_camera(world.robot("r1")) == {"behind": "item", "r3": "robot"}


def test_the_camera_sees_the_home_area_and_describes_objects() -> None:
    world = world_of(RobotSpec("r1", (2.5, 2.5)), RobotSpec("r2", (3.0, 2.5)),
                     items={"i-1": (2.0, 2.0)})
    cam = world.robot("r1").sensors()[0]
    frame = cam.read(0.0)
    ops = list(cam.interpret(frame, WorldModeler().view.snapshot(), 0.0))
    objs = {op.obj.id: op.obj for op in ops if isinstance(op, Upsert)}
    assert sorted(objs) == ["home", "i-1", "r2"]
    assert objs[HOME_ID].attributes["radius"] == 1.0 and objs[HOME_ID].type == "home"
    assert objs["r2"].attributes["holding"] is None
    assert all(o.source == "sensor:camera" and o.timestamp == 0.0 for o in objs.values())


def test_the_camera_forgets_items_that_left_its_view() -> None:
    world = world_of(RobotSpec("r1", (5, 5)), RobotSpec("r2", (5.2, 5)), items={"i-1": (5, 5)})
    wm = WorldModeler()
    cam = world.robot("r1").sensors()[0]
    wm.process(cam, cam.read(0.0), 0.0)
    assert "i-1" in wm.view.snapshot()
    assert world.robot("r2").grip()  # r2 takes the item and carries it out of view
    world.robot("r2").drive(0.5, 0.0)
    world.run(80)
    ops = list(cam.interpret(cam.read(world.now), wm.view.snapshot(), world.now))
    assert Delete("i-1", missing_ok=True) in ops
    wm.apply(ops)
    assert "i-1" not in wm.view.snapshot()


def test_the_range_scanners_report_robots_within_one_metre() -> None:
    world = world_of(RobotSpec("r1", (5, 5), ranger=RangeSpec(range=1.0)),
                     RobotSpec("near", (5.9, 5)), RobotSpec("far", (5, 6.1)))
    ranger = world.robot("r1").sensors()[1]
    reading = ranger.read(0.0)
    assert [s.id for s in reading] == ["near"]
    (op,) = ranger.interpret(reading, WorldModeler().view.snapshot(), 0.0)
    assert isinstance(op, Upsert) and op.obj.source == "sensor:range"
    lonely = world_of(RobotSpec("r1", (5, 5)))
    assert lonely.robot("r1").sensors()[1].read(0.0) is None  # nothing to report


# -- the radio -------------------------------------------------------------------------------
def hello(sender: str, to: str | None = None, n: int = 0) -> Message:
    return Message("hello", sender, to, {"n": n})


def test_a_message_is_delivered_at_the_next_tick_to_everyone_but_the_sender() -> None:
    world = world_of(RobotSpec("r1", (1, 1)), RobotSpec("r2", (2, 2)), RobotSpec("r3", (3, 3)))
    world.robot("r1").send(hello("r1"))
    assert world.robot("r2").receive() == []
    world.step()
    got = world.robot("r2").receive()
    assert [(m.kind, m.key) for m in got] == [("hello", "r1#1")]  # numbered by the device
    assert world.robot("r3").receive() == got and world.robot("r1").receive() == []
    assert world.robot("r2").receive() == []  # each message once


def test_latency_unicast_and_range() -> None:
    radio = RadioModel(latency_ticks=3, range=5.0)
    world = world_of(RobotSpec("r1", (1, 1)), RobotSpec("r2", (2, 2)),
                     RobotSpec("r3", (9, 9)), radio=radio)
    world.robot("r1").send(hello("r1", to="r2"))
    world.robot("r1").send(hello("r1", to="nobody"))
    world.robot("r1").send(hello("r1"))  # r3 is out of range
    world.run(2)
    assert world.robot("r2").receive() == []
    world.step()
    assert [m.addressee for m in world.robot("r2").receive()] == ["r2", None]
    world.run(5)
    assert world.robot("r3").receive() == []
    events = [e for rec in world.trace() for e in rec.events if e.startswith("lose")]
    assert events == ["lose r1#2 -> nobody (no such robot)", "lose r1#3 -> r3 (range)"]


def test_a_robot_cannot_send_in_another_robots_name() -> None:
    world = world_of(RobotSpec("r1", (1, 1)), RobotSpec("r2", (2, 2)))
    with pytest.raises(ValueError, match="cannot send"):
        world.robot("r1").send(hello("r2"))


def chatter(radio: RadioModel, seed: int, steps: int = 60) -> ScriptedWorld:
    robots = [RobotSpec(f"r{i}", (1.0 + i, 1.0 + i)) for i in range(4)]
    world = world_of(*robots, radio=radio, seed=seed)
    for k in range(steps):
        for i, r in enumerate(world.robots):
            r.drive(0.1 * (i - 1.5), 0.05)
            r.send(hello(r.robot_id, n=k))
        world.step()
    world.run(radio.latency_ticks + radio.jitter_ticks + 1)  # let every copy land
    return world


def test_the_same_seed_gives_the_same_trace_and_another_seed_another() -> None:
    radio = RadioModel(loss=0.3, reorder=True, jitter_ticks=2, duplicate=0.1)
    assert chatter(radio, seed=5).trace_sha256() == chatter(radio, seed=5).trace_sha256()
    assert chatter(radio, seed=5).trace_sha256() != chatter(radio, seed=6).trace_sha256()
    assert chatter(RadioModel(), 5).trace_sha256() == chatter(RadioModel(), 6).trace_sha256()


def test_loss_drops_about_its_share_of_deliveries() -> None:
    world = chatter(RadioModel(loss=0.3), seed=1, steps=100)
    events = [e.split()[0] for rec in world.trace() for e in rec.events]
    lost, sent = events.count("lose"), events.count("send") * 3  # 3 receivers each
    assert 0.25 < lost / sent < 0.35
    assert events.count("deliver") == sent - lost


def received_order(world: ScriptedWorld, robot: str) -> list[tuple[str, int]]:
    return [(m.sender, m.fields["n"]) for m in world.robot(robot).receive()]


def test_reordering_and_duplicates() -> None:
    in_order = received_order(chatter(RadioModel(), seed=2), "r0")
    assert in_order == sorted(in_order, key=lambda sn: (sn[1], sn[0]))
    shuffled = received_order(chatter(RadioModel(reorder=True, jitter_ticks=2), seed=2), "r0")
    assert sorted(shuffled) == sorted(in_order) and shuffled != in_order
    doubled = received_order(chatter(RadioModel(duplicate=1.0), seed=2), "r0")
    assert len(doubled) == 2 * len(in_order)


def test_the_trace_records_positions_holdings_and_radio_events() -> None:
    world = world_of(RobotSpec("r1", (1, 1)), RobotSpec("r2", (2, 2)), items={"i-1": (1, 1)})
    world.robot("r1").grip()
    world.robot("r1").send(hello("r1", to="r2"))
    world.step()
    (rec,) = world.trace()
    assert rec.tick == 1 and rec.robots[0] == ("r1", 1.0, 1.0, 0.0, "i-1")
    assert rec.items == (("i-1", 1.0, 1.0, "r1"),)
    assert rec.events == ("grip r1 i-1", "send r1#1 hello to r2", "deliver r1#1 -> r2")


# -- gripper and home ------------------------------------------------------------------------
def test_grip_catches_the_nearest_free_item_within_reach() -> None:
    world = world_of(RobotSpec("r1", (5, 5), reach=0.3), RobotSpec("r2", (5, 5)),
                     items={"a": (5.2, 5), "b": (5.1, 5), "far": (5.5, 5)})
    r1, r2 = world.robot("r1"), world.robot("r2")
    assert r1.grip() and r1.state().held_item == "b"
    assert r1.grip() and r1.state().held_item == "b"  # already holding
    assert r2.grip() and r2.state().held_item == "a"  # b is taken
    assert world.held_items() == {"a": "r2", "b": "r1"}
    lonely = world_of(RobotSpec("r1", (5, 5)), items={"far": (6, 5)})
    assert not lonely.robot("r1").grip() and lonely.robot("r1").state().held_item is None


def test_a_held_item_moves_with_its_holder_and_stays_where_released() -> None:
    world = world_of(RobotSpec("r1", (5, 5), max_speed=1.0), RobotSpec("mate", (5, 4.5)),
                     items={"i-1": (5, 5)})
    r1 = world.robot("r1")
    r1.grip()
    assert world.supporters("i-1", 0.6) == ["mate"]
    r1.drive(1.0, 0.0)
    world.run(10)
    assert world.items()["i-1"] == world.position("r1") == pytest.approx(Point(6.0, 5.0))
    assert world.supporters("i-1", 0.6) == []  # the mate stayed behind
    r1.release()
    r1.drive(-1.0, 0.0)
    world.run(5)
    assert world.items()["i-1"] == pytest.approx(Point(6.0, 5.0)) and world.delivered == []
    assert world.supporters("i-1", 5.0) == []  # not held


def test_an_item_released_in_the_home_area_is_delivered() -> None:
    world = world_of(RobotSpec("r1", (3, 1), max_speed=1.0), items={"i-1": (3, 1)})
    r1 = world.robot("r1")
    assert r1.grip()
    r1.drive(-1.0, 0.0)
    world.run(20)  # to (1, 1): inside the 1 m disc around (1, 1)
    r1.release()
    assert [(d.item, d.robot) for d in world.delivered] == [("i-1", "r1")]
    assert world.items() == {} and r1.state().held_item is None
    world.step()
    assert "home i-1 by r1" in world.trace()[-1].events


# -- inside the simulated runtime ------------------------------------------------------------
FOCUS = FocusConfig({"item": Radius(2.0, dims=2), "robot": Radius(2.0, dims=2),
                     "home": EverywhereMetric(), "communication": EverywhereMetric()})
ITEMS = {f"i-{k}": (1.0 + (k * 37 % 80) / 10, 1.0 + (k * 53 % 80) / 10) for k in range(30)}


def focused_run(seed: int) -> tuple[ScriptedWorld, WorldModeler, MapFocuser, SimulatedRuntime]:
    cam = CameraSpec(period=0.2, latency=0.1, range=3.0, fov=None)  # all round
    world = ScriptedWorld(arena=(10, 10), home=HomeArea.corner(2.0), items=ITEMS, dt=0.05,
                          robots=[RobotSpec("r1", (2, 2), camera=cam), RobotSpec("r2", (8, 8))],
                          seed=seed)
    r1 = world.robot("r1")
    wm = WorldModeler(types=package_messages().copy())
    focuser = MapFocuser(wm.view, FOCUS, r1.state, period=0.05)
    runtime = SimulatedRuntime(wm, r1.sensors(), [world, focuser])
    r1.drive(0.4, 0.3)
    world.robot("r2").send(Message("help_call", "r2", None,
                                   {"call": "r2/1", "concerns": "i-3", "position": (8.0, 8.0)}))
    runtime.run_until(5.0)
    r1.drive(0.0, 0.0)
    runtime.run_until(6.0)  # stand still: the camera catches up
    return world, wm, focuser, runtime


def test_the_focused_map_holds_the_items_within_the_focus_radius() -> None:
    world, wm, focuser, _ = focused_run(seed=3)
    pose = world.position("r1")
    assert pose == pytest.approx(Point(4.0, 3.5))
    truth = {i for i, p in world.items().items() if distance2d(p, pose) <= 2.0}
    focused = {o.id for o in focuser.focused_map if o.type == "item"}
    assert truth and focused == truth
    seen = {o.id for o in wm.view.snapshot().values() if o.type == "item"}
    assert seen > focused  # the model knows more than is local
    calls = [o for o in focuser.focused_map if o.type == "communication"]
    assert [(o.attributes["kind"], o.location) for o in calls] == [("help_call", EVERYWHERE)]
    assert HOME_ID in focuser.focused_map


def test_the_whole_stack_is_deterministic() -> None:
    a, _, fa, ra = focused_run(seed=9)
    b, _, fb, rb = focused_run(seed=9)
    assert a.trace_sha256() == b.trace_sha256()
    assert [str(e) for e in ra.trace] == [str(e) for e in rb.trace]
    assert fa.focused_map.ids() == fb.focused_map.ids()


def test_a_team_runs_in_lockstep_one_runtime_per_robot() -> None:
    world = ScriptedWorld(arena=(10, 10), home=HomeArea.corner(2.0), items=ITEMS, dt=0.05,
                          robots=[RobotSpec("r1", (2, 2)), RobotSpec("r2", (8, 7))], seed=1)
    focusers, runtimes = {}, []
    for robot in world.robots:
        wm = WorldModeler(types=package_messages().copy())
        focusers[robot.robot_id] = MapFocuser(wm.view, FOCUS, robot.state, period=0.05)
        runtimes.append(SimulatedRuntime(wm, robot.sensors(), [focusers[robot.robot_id]]))
    world.robot("r1").drive(0.3, 0.0)
    world.robot("r2").send(Message("heartbeat", "r2", "r1", {"call": "r2/1"}))
    world.run_with(runtimes, 3.0)
    assert world.now == pytest.approx(3.0) and runtimes[0].now == pytest.approx(3.0)
    world.robot("r1").drive(0.0, 0.0)
    world.run_with(runtimes, 4.0)
    for rid, focuser in focusers.items():
        pose = world.position(rid)
        truth = {i for i, p in world.items().items() if distance2d(p, pose) <= 2.0}
        assert truth and {o.id for o in focuser.focused_map if o.type == "item"} == truth
    told = [o.attributes["kind"] for o in focusers["r1"].focused_map if o.type == "communication"]
    assert told == ["heartbeat"]
    assert not any(o.type == "communication" for o in focusers["r2"].focused_map)
