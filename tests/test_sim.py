"""The pymunk simulator: physics, sensors, radio and the enforced two-robot carry rule."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapfocus.errors import MapFocusError
from mapfocus.lang.scenario import (
    ArenaSpec,
    CameraSpec,
    GpsSpec,
    ItemsSpec,
    RadioSpec,
    RangeSpec,
    RobotEntry,
    RobotType,
    Scenario,
    TaskSpec,
    TeamSpec,
)
from mapfocus.model.messages import Message
from mapfocus.model.modeler import WorldModeler
from mapfocus.model.perception import Frame
from mapfocus.sim.radio import Radio
from mapfocus.sim.world import LayoutError, SimWorld


def scenario(members: list[tuple[str, tuple[float, float], float]],
             items: list[tuple[float, float]], **kind: object) -> Scenario:
    bot = RobotType("bot", **kind)  # type: ignore[arg-type]
    return Scenario(
        "t", robot_types={"bot": bot},
        team=TeamSpec(members=tuple(RobotEntry(i, "bot", p, h) for i, p, h in members)),
        items=ItemsSpec(positions=tuple(items)), task=TaskSpec(support_radius=1.2))


def steps(world: SimWorld, n: int) -> None:
    for _ in range(n):
        world.step()


def declare_support(world: SimWorld, holder: str, mate: str, item: str) -> None:
    """What the handshake puts on the air: the holder's confirm, then the mate's heartbeat."""
    world.robot(holder).send(Message("confirm", holder, mate, {"call": f"{holder}/1",
                                                               "concerns": item}))
    steps(world, 3)
    world.robot(mate).send(Message("heartbeat", mate, holder, {"call": f"{holder}/1"}))
    steps(world, 1)


# -- the task rule ---------------------------------------------------------------------
def test_a_lone_holder_cannot_move_its_item_and_the_attempt_is_counted_once() -> None:
    world = SimWorld(scenario([("r0", (5.0, 5.0), 0.0), ("r1", (8.0, 8.0), 0.0)],
                              [(5.25, 5.0)]))
    assert world.robot("r0").grip() and world.robot("r0").state().held_item == "i0"
    world.robot("r0").drive(0.3, 0.0)
    steps(world, 40)
    assert world.true_position("r0") == pytest.approx((5.0, 5.0), abs=1e-6)
    assert world.item_states()["i0"][:2] == pytest.approx((5.25, 5.0), abs=1e-6)
    assert world.violations == 1
    events = world.take_events()
    assert events.count("refuse move r0 i0 (unsupported)") == 1


def test_a_declared_supporter_within_the_radius_lets_the_item_move() -> None:
    world = SimWorld(scenario([("r0", (5.0, 5.0), 0.0), ("r1", (4.4, 5.0), 0.0)],
                              [(5.25, 5.0)]))
    world.robot("r0").grip()
    world.robot("r0").drive(0.2, 0.0)
    steps(world, 1)
    assert world.violations == 1  # nobody has declared support yet
    world.robot("r0").drive(0.0, 0.0)
    declare_support(world, "r0", "r1", "i0")
    assert world.supporters("r0") == ["r1"]
    world.robot("r0").drive(0.2, 0.0)
    world.robot("r1").drive(0.2, 0.0)
    steps(world, 20)
    assert world.true_position("r0")[0] == pytest.approx(5.2, abs=1e-6)
    assert world.item_states()["i0"][0] == pytest.approx(5.45, abs=1e-6)
    world.robot("r1").drive(-0.5, 0.0)  # the mate walks away: the item stops
    steps(world, 40)
    assert world.supporters("r0") == []
    assert world.violations == 2


def test_proximity_without_a_declaration_is_not_support() -> None:
    world = SimWorld(scenario([("r0", (5.0, 5.0), 0.0), ("r1", (4.6, 5.0), 0.0)],
                              [(5.25, 5.0)]))
    world.robot("r0").grip()
    world.robot("r0").send(Message("confirm", "r0", "r1", {"call": "r0/1", "concerns": "i0"}))
    steps(world, 5)  # confirmed, but r1 never declared its support itself
    assert world.supporters("r0") == []


def test_release_ends_the_declaration() -> None:
    world = SimWorld(scenario([("r0", (5.0, 5.0), 0.0), ("r1", (4.6, 5.0), 0.0)],
                              [(5.25, 5.0)]))
    world.robot("r0").grip()
    declare_support(world, "r0", "r1", "i0")
    world.robot("r1").send(Message("release", "r1", "r0", {"call": "r0/1"}))
    steps(world, 1)
    assert world.supporters("r0") == []


def test_an_item_that_needs_two_supporters_moves_only_with_both_near() -> None:
    """The carry rule of the scenario: ``task.supporters: 2``."""
    sc = scenario([("r0", (5.0, 5.0), 0.0), ("r1", (4.4, 5.0), 0.0), ("r2", (4.6, 4.4), 0.0)],
                  [(5.25, 5.0)])
    world = SimWorld(dataclasses.replace(sc, task=TaskSpec(support_radius=1.2, supporters=2)))
    world.robot("r0").grip()
    declare_support(world, "r0", "r1", "i0")
    assert world.supporters("r0") == ["r1"] and not world.supported("r0")
    world.robot("r0").drive(0.2, 0.0)
    steps(world, 10)  # one supporter is not enough
    assert world.true_position("r0") == pytest.approx((5.0, 5.0), abs=1e-6)
    assert world.violations == 1
    world.robot("r0").drive(0.0, 0.0)
    world.robot("r0").send(Message("confirm", "r0", "r2", {"call": "r0/2", "concerns": "i0"}))
    steps(world, 3)
    world.robot("r2").send(Message("heartbeat", "r2", "r0", {"call": "r0/2"}))
    steps(world, 1)
    assert world.supporters("r0") == ["r1", "r2"] and world.supported("r0")
    world.robot("r0").drive(0.2, 0.0)
    steps(world, 20)
    assert world.true_position("r0")[0] == pytest.approx(5.2, abs=1e-6)
    assert world.violations == 1
    world.robot("r0").drive(0.0, 0.0)
    world.robot("r0").send(Message("release", "r0", "r2", {"call": "r0/2"}))
    steps(world, 1)  # the holder released one of them: one is left, and not enough
    assert world.supporters("r0") == ["r1"] and not world.supported("r0")
    world.robot("r0").release()  # outside home: dropped; the pacts stay until delivery
    assert world.violations == 1


def test_the_carry_rule_counts_the_messages_the_scenario_names() -> None:
    sc = scenario([("r0", (5.0, 5.0), 0.0), ("r1", (4.6, 5.0), 0.0)], [(5.25, 5.0)])
    task = TaskSpec(opened_by="enlist", declared_by="with_you", ended_by=("bye", "quit"))
    world = SimWorld(dataclasses.replace(sc, task=task))
    world.robot("r0").grip()
    declare_support(world, "r0", "r1", "i0")  # confirm and heartbeat: not this rule's
    assert world.supporters("r0") == []
    world.robot("r0").send(Message("enlist", "r0", "r1", {"call": "c1", "concerns": "i0"}))
    steps(world, 3)
    world.robot("r1").send(Message("with_you", "r1", "r0", {"call": "c1"}))
    steps(world, 1)
    assert world.supporters("r0") == ["r1"]
    world.robot("r1").send(Message("release", "r1", "r0", {"call": "c1"}))
    steps(world, 1)  # not an end of this rule
    assert world.supporters("r0") == ["r1"]
    world.robot("r1").send(Message("quit", "r1", "r0", {"call": "c1"}))
    steps(world, 1)
    assert world.supporters("r0") == []


def test_delivery_needs_support_and_then_counts_and_removes_the_item() -> None:
    world = SimWorld(scenario([("r0", (1.0, 1.0), 0.0), ("r1", (0.5, 1.6), 0.0)],
                              [(1.25, 1.0), (7.0, 7.0)]))
    world.robot("r0").grip()
    world.robot("r0").release()  # in the home area, unsupported: refused
    assert world.robot("r0").state().held_item == "i0" and world.violations == 1
    assert not world.delivered
    declare_support(world, "r0", "r1", "i0")
    world.robot("r0").release()
    assert [d.item for d in world.delivered] == ["i0"]
    assert "i0" not in world.item_states() and world.robot("r0").state().held_item is None
    assert not world.complete  # i1 is still out there


def test_releasing_outside_home_drops_the_item_on_the_floor() -> None:
    world = SimWorld(scenario([("r0", (5.0, 5.0), 0.0)], [(5.25, 5.0)]))
    world.robot("r0").grip()
    world.robot("r0").release()
    assert world.item_states()["i0"] == pytest.approx((5.25, 5.0, None))
    assert not world.delivered and world.violations == 0


def test_the_gripper_reaches_only_so_far() -> None:
    world = SimWorld(scenario([("r0", (5.0, 5.0), 0.0)], [(5.6, 5.0)]))
    assert not world.robot("r0").grip()
    assert world.robot("r0").state().held_item is None


# -- physics ---------------------------------------------------------------------------
def test_walls_stop_robots_and_speeds_are_capped() -> None:
    world = SimWorld(scenario([("r0", (1.0, 5.0), 0.0)], [], max_speed=0.5))
    world.robot("r0").drive(-3.0, 0.0)
    steps(world, 10)
    assert world.true_position("r0")[0] == pytest.approx(0.75, abs=1e-6)  # 0.5 m/s, not 3
    steps(world, 100)
    assert world.true_position("r0")[0] == pytest.approx(0.15, abs=1e-3)


def test_robots_push_items_on_the_floor() -> None:
    world = SimWorld(scenario([("r0", (4.0, 5.0), 0.0)], [(4.5, 5.0)]))
    world.robot("r0").drive(0.4, 0.0)
    steps(world, 40)
    x, _, holder = world.item_states()["i0"]
    assert x > 4.6 and holder is None


# -- sensors ---------------------------------------------------------------------------
def test_range_scanners_see_robots_but_not_walls() -> None:
    world = SimWorld(scenario([("r0", (0.3, 5.0), 0.0), ("r1", (1.0, 5.0), 0.0)], []))
    distances, angles = world.range_scan("r0")
    assert len(distances) == 12 and angles[0] == pytest.approx(0.0)
    assert distances[0] == pytest.approx(1.0 - 0.3 - 0.15 - 0.15)  # edge to edge
    assert all(math.isinf(d) for d in distances[3:10])  # the wall behind is not seen
    alone = SimWorld(scenario([("r0", (0.3, 5.0), 0.0)], []))
    assert all(math.isinf(d) for d in alone.range_scan("r0")[0])


def test_range_scans_match_a_per_ray_reference() -> None:
    rng = np.random.default_rng(3)
    members = [(f"r{k}", (float(x), float(y)), float(h)) for k, (x, y, h) in
               enumerate(zip(rng.uniform(1, 4, 8), rng.uniform(1, 4, 8),
                             rng.uniform(-3, 3, 8), strict=True))]
    try:
        world = SimWorld(scenario(members, []))
    except LayoutError:
        pytest.skip("random layout overlaps")
    pos = {rid: world.true_position(rid) for rid, _, _ in members}
    for rid, _, h in members:
        distances, _ = world.range_scan(rid)
        for k, d in enumerate(distances):
            a = h + 2 * math.pi * k / 12
            ox, oy = pos[rid][0] + 0.15 * math.cos(a), pos[rid][1] + 0.15 * math.sin(a)
            best = math.inf
            for other, (cx, cy) in pos.items():
                if other == rid:
                    continue
                for step in range(0, 1001):  # march the ray 1 mm at a time
                    t = step / 1000
                    if math.hypot(ox + t * math.cos(a) - cx, oy + t * math.sin(a) - cy) <= 0.15:
                        best = min(best, t)
                        break
            assert (math.isinf(d) and math.isinf(best)) or abs(d - best) < 2e-3


def _camera_frame(world: SimWorld, rid: str) -> Frame:
    frame = world.robot(rid).sensors()[0].read(world.now)
    assert isinstance(frame, Frame)
    return frame


def test_the_camera_sees_within_its_field_of_view_and_range() -> None:
    sc = scenario([("r0", (5.0, 5.0), 0.0)], [(6.0, 5.0), (4.0, 5.0), (8.5, 5.0)],
                  camera=CameraSpec(fov=math.radians(90.0), range=3.0))
    seen = {s.id for s in _camera_frame(SimWorld(sc), "r0").seen}
    assert seen == {"i0"}  # i1 is behind, i2 too far


def test_the_camera_places_what_it_sees_with_the_gps_fix() -> None:
    sc = scenario([("r0", (5.0, 5.0), 0.0)], [(6.0, 5.0)], gps=GpsSpec(noise=0.5))
    world = SimWorld(sc)
    fix = world.robot("r0").state().pose
    assert (fix.x, fix.y) != (5.0, 5.0)  # a noisy fix
    item = next(s for s in _camera_frame(world, "r0").seen if s.id == "i0")
    assert (item.location.x - fix.x, item.location.y - fix.y) == pytest.approx((1.0, 0.0))


def test_the_camera_forgets_items_that_are_gone() -> None:
    world = SimWorld(scenario([("r0", (5.0, 5.0), 0.0), ("r1", (5.0, 8.0), 0.0)],
                              [(6.0, 5.0)]))
    camera = world.robot("r0").sensors()[0]
    modeler = WorldModeler()
    modeler.process(camera, camera.read(0.0), 0.0)
    assert "i0" in modeler.view
    world.physics.remove_item("i0")  # taken away while we looked
    modeler.process(camera, camera.read(0.1), 0.1)
    assert "i0" not in modeler.view and "home" not in modeler.view


# -- radio -----------------------------------------------------------------------------
def _radio(**spec: object) -> Radio:
    return Radio(RadioSpec(**spec), dt=0.05, rng=np.random.default_rng(1))  # type: ignore[arg-type]


def test_bandwidth_queues_what_it_cannot_send_yet() -> None:
    radio = _radio(bandwidth=10.0, latency=0.05)
    for k in range(5):
        radio.submit(Message("hello", "r0", "r1", sent_at=0.0, seq=k + 1))
    where = {"r0": (0.0, 0.0), "r1": (1.0, 0.0)}
    sent_per_tick = [len(radio.transmit(t, where)) for t in range(1, 11)]
    assert sent_per_tick == [1, 0, 1, 0, 1, 0, 1, 0, 1, 0]  # 10 msg/s at 20 steps/s


def test_range_and_loss_drop_deliveries() -> None:
    radio = _radio(range=2.0)
    radio.submit(Message("hello", "r0", None, sent_at=0.0, seq=1))
    events = radio.transmit(1, {"r0": (0.0, 0.0), "r1": (1.0, 0.0), "r2": (5.0, 0.0)})
    assert "lose r0#1 -> r2 (range)" in events
    assert [r for r, _ in radio.due(2)] == ["r1"]
    lossy = _radio(loss=0.5)
    for k in range(400):
        lossy.submit(Message("hello", "r0", "r1", sent_at=0.0, seq=k + 1))
    lossy.transmit(1, {"r0": (0.0, 0.0), "r1": (1.0, 0.0)})
    assert 150 < len(lossy.due(2)) < 250


def test_beacons_tell_partners_where_the_sender_is() -> None:
    world = SimWorld(scenario([("r0", (5.0, 5.0), 0.0), ("r1", (2.0, 2.0), 0.0)], []))
    world.robot("r0").send(Message("heartbeat", "r0", "r1", {"call": "r0/1"}))
    steps(world, 3)
    (msg,) = world.robot("r1").receive()
    assert msg.fields["position"] == (5.0, 5.0)


# -- layout and invariants -------------------------------------------------------------
def test_layout_is_seeded_and_items_do_not_depend_on_the_team_size() -> None:
    def world(seed: int, n: int) -> SimWorld:
        return SimWorld(Scenario("t", seed=seed, robot_types={"bot": RobotType("bot")},
                                 team=TeamSpec(size=n), items=ItemsSpec(count=6)))
    assert world(4, 3).item_states() == world(4, 3).item_states()
    assert world(4, 3).item_states() == world(4, 9).item_states()
    assert world(4, 3).item_states() != world(5, 3).item_states()
    w = world(4, 9)
    x0, y0, x1, y1 = w.home_box
    for x, y, _ in w.item_states().values():
        assert not (x0 <= x <= x1 and y0 <= y <= y1)
        assert 0.5 <= x <= 9.5 and 0.5 <= y <= 9.5


def test_too_many_robots_is_a_clear_error() -> None:
    sc = Scenario("crowd", robot_types={"bot": RobotType("bot", radius=1.0)},
                  team=TeamSpec(size=200), arena=ArenaSpec(width=5, height=5))
    with pytest.raises(LayoutError, match="cannot place 200 robots") as caught:
        SimWorld(sc)
    assert isinstance(caught.value, MapFocusError) and caught.value.part == "robots"


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 6),
       moves=st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=6))
def test_bodies_stay_in_the_arena_and_each_item_has_at_most_one_holder(
        seed: int, n: int, moves: list[tuple[float, float]]) -> None:
    bot = RobotType("bot", range=RangeSpec(noise=0.01))
    world = SimWorld(Scenario("p", seed=seed, robot_types={"bot": bot},
                              team=TeamSpec(size=n), items=ItemsSpec(count=8)))
    for k, (vx, vy) in enumerate(moves * 10):
        robot = world.robots[k % n]
        robot.drive(vx, vy)
        if k % 7 == 0:
            robot.grip()
        if k % 11 == 0:
            robot.release()
        world.step()
        for x, y, _, _ in world.robot_states().values():
            assert 0.0 < x < 10.0 and 0.0 < y < 10.0
        holders = [r.held for r in world.robots if r.held is not None]
        assert len(holders) == len(set(holders))
        for item, (_, _, holder) in world.item_states().items():
            assert holder is None or world.robot(holder).held == item


def test_handshake_messages_become_the_senders_intentions() -> None:
    world = SimWorld(scenario([("r0", (5.0, 5.0), 0.0), ("r1", (2.0, 2.0), 0.0)], []))
    radio = world.robot("r1").sensors()[2]
    modeler = WorldModeler()
    world.robot("r0").send(Message("help_call", "r0", None, {"call": "r0/1", "concerns": "i0",
                                                              "position": (5.0, 5.0)}))
    steps(world, 3)
    modeler.process(radio, radio.read(world.now), world.now)
    intent = modeler.view.get("intent:r0")
    assert intent is not None and intent.type == "intention"
    assert (intent.attributes["kind"], intent.attributes["concerns"]) == ("carry", "i0")
    assert (intent.location.x, intent.location.y) == (5.0, 5.0)  # type: ignore[union-attr]
    world.robot("r0").send(Message("release", "r0", "r1", {"call": "r0/1"}))
    steps(world, 3)
    modeler.process(radio, radio.read(world.now), world.now)
    assert modeler.view.get("intent:r0") is None
