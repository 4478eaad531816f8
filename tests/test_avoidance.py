"""Range-scanner obstacle avoidance (:mod:`mapfocus.robot.avoidance`).

:func:`bend` is the rule, checked on numbers and on its invariants;
:class:`AvoidingAdapter` is the reflex under every drive, checked on robots
of the pymunk simulator whose range scanners (:mod:`mapfocus.sim.sensors`)
put the ``obstacle`` objects it reads into a focused map.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from mapfocus.lang.scenario import ItemsSpec, RobotEntry, RobotType, Scenario, TeamSpec
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.messages import Message
from mapfocus.model.modeler import Delete, Upsert
from mapfocus.model.space import Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.adapter import RobotAdapter
from mapfocus.robot.avoidance import RANGE_SOURCE, AvoidingAdapter, bend
from mapfocus.sim.world import SimRobot, SimWorld

RADIUS, GAP = 0.15, 0.2
HERE = Point(0.0, 0.0)


def _dot(a: tuple[float, float], b: tuple[float, float]) -> float:
    return a[0] * b[0] + a[1] * b[1]


# -- the rule ---------------------------------------------------------------------------


def test_a_hit_at_contact_turns_the_whole_approach_to_the_right() -> None:
    # 0.15 m ahead: touching my surface (w = 1); right of +x is -y.
    assert bend((0.4, 0.0), HERE, RADIUS, [Point(0.15, 0.0)], gap=GAP) == (0.0, -0.4)


def test_the_approach_is_removed_in_proportion_to_the_closeness() -> None:
    # Clearance 0.05 m of a 0.2 m zone: w = 0.75 of the approach goes, as much is added sideways.
    vx, vy = bend((0.4, 0.0), HERE, RADIUS, [Point(0.2, 0.0)], gap=GAP)
    assert (vx, vy) == pytest.approx((0.1, -0.3))


@pytest.mark.parametrize("hit", [
    Point(0.35, 0.0),    # clearance exactly the gap: at the edge of the zone
    Point(2.0, 0.0),     # far away
    Point(-0.2, 0.0),    # behind
    Point(0.0, 0.2),     # beside: the command does not approach it
    Point(0.0, 0.0),     # at my centre: no direction to it
])
def test_hits_that_the_command_does_not_approach_within_the_gap_change_nothing(
        hit: Point) -> None:
    assert bend((0.4, 0.0), HERE, RADIUS, [hit], gap=GAP) == (0.4, 0.0)


def test_no_command_and_no_gap_change_nothing() -> None:
    near = [Point(0.16, 0.0)]
    assert bend((0.0, 0.0), HERE, RADIUS, near, gap=GAP) == (0.0, 0.0)
    assert bend((0.4, 0.0), HERE, RADIUS, near, gap=0.0) == (0.4, 0.0)


def test_two_robots_meeting_head_on_both_turn_right_and_pass() -> None:
    a, b = Point(0.0, 0.0), Point(0.4, 0.0)
    va = bend((0.3, 0.0), a, RADIUS, [Point(0.25, 0.0)], gap=GAP)   # b's surface
    vb = bend((-0.3, 0.0), b, RADIUS, [Point(0.15, 0.0)], gap=GAP)  # a's surface
    assert va[1] < 0 < vb[1]  # a to its right (south), b to its right (north)
    assert va[1] == pytest.approx(-vb[1]) and va[0] == pytest.approx(-vb[0])


coords = st.floats(-1.0, 1.0, allow_nan=False)
speeds = st.tuples(coords, coords)
hit_lists = st.lists(st.tuples(coords, coords).map(lambda p: Point(*p)), max_size=6)


@given(command=speeds, hits=hit_lists, gap=st.floats(0.0, 0.5))
def test_the_result_is_never_faster_than_the_command(
        command: tuple[float, float], hits: list[Point], gap: float) -> None:
    out = bend(command, HERE, RADIUS, hits, gap=gap)
    assert math.hypot(*out) <= math.hypot(*command) + 1e-9


@given(command=speeds, hits=hit_lists)
def test_a_command_moving_away_from_every_hit_is_left_as_it_is(
        command: tuple[float, float], hits: list[Point]) -> None:
    away = [h for h in hits if _dot(command, (h.x, h.y)) <= 0.0]
    assert bend(command, HERE, RADIUS, away, gap=GAP) == pytest.approx(command, abs=1e-12)


@given(command=speeds, x=st.floats(0.151, 0.35), y=st.floats(-0.3, 0.3))
def test_one_hit_the_approach_shrinks_by_closeness_and_the_turn_is_right(
        command: tuple[float, float], x: float, y: float) -> None:
    hit = Point(x, y)
    d = math.hypot(x, y)
    u = (x / d, y / d)
    toward = _dot(command, u)
    assume(toward > 1e-6 and d - RADIUS < GAP)
    w = min(1.0, 1.0 - (d - RADIUS) / GAP)
    out = bend(command, HERE, RADIUS, [hit], gap=GAP)
    assert _dot(out, u) <= (1.0 - w) * toward + 1e-9  # less approach, by w at least
    right = (u[1], -u[0])
    assert _dot(out, right) >= _dot(command, right) - 1e-9  # turned to the right of u


@given(command=speeds, hits=hit_lists, angle=st.floats(-math.pi, math.pi))
def test_the_rule_does_not_depend_on_the_room_frame(
        command: tuple[float, float], hits: list[Point], angle: float) -> None:
    c, s = math.cos(angle), math.sin(angle)

    def rot(x: float, y: float) -> tuple[float, float]:
        return (c * x - s * y, s * x + c * y)

    turned = bend(rot(*command), HERE, RADIUS, [Point(*rot(h.x, h.y)) for h in hits], gap=GAP)
    assert turned == pytest.approx(rot(*bend(command, HERE, RADIUS, hits, gap=GAP)), abs=1e-9)


# -- the adapter, on the simulator's robots ---------------------------------------------------


def _world(gap: float = 0.15) -> SimWorld:
    """r0 at (3, 5) heading east; r1 0.4 m east of it: 0.1 m between their surfaces."""
    members = (RobotEntry("r0", "bot", (3.0, 5.0), 0.0), RobotEntry("r1", "bot", (3.4, 5.0),
                                                                     math.pi))
    return SimWorld(Scenario("avoid", robot_types={"bot": RobotType("bot", avoidance=gap)},
                             team=TeamSpec(members=members), items=ItemsSpec(count=0), seed=3))


def _scan_into(robot: SimRobot, fm: FocusedMap) -> None:
    """The robot's range scanners, read now and written into ``fm``."""
    scanners = robot.sensors()[1]
    assert scanners.name == "range"
    t = robot.now()
    for op in scanners.interpret(scanners.read(t), fm.snapshot(), t):
        if isinstance(op, Delete):
            fm._delete(op.object_id)
        elif isinstance(op, Upsert):
            (fm._update if op.obj.id in fm else fm._insert)(op.obj)


@pytest.fixture
def avoiding() -> tuple[SimWorld, AvoidingAdapter]:
    world = _world()
    r0, fm = world.robot("r0"), FocusedMap()
    _scan_into(r0, fm)
    return world, AvoidingAdapter(r0, fm, radius=r0.kind.radius, gap=r0.kind.avoidance)


def test_the_scanners_hit_the_mate_ahead(avoiding: tuple[SimWorld, AvoidingAdapter]) -> None:
    _, adapter = avoiding
    [hit] = adapter.hits()  # one ray of the ring of 12 meets r1
    assert (hit.x, hit.y) == pytest.approx((3.25, 5.0))


def test_a_drive_toward_the_mate_is_bent_right_and_slowed(
        avoiding: tuple[SimWorld, AvoidingAdapter]) -> None:
    world, adapter = avoiding
    adapter.drive(0.4, 0.0)
    # Clearance 0.1 m of a 0.15 m zone: a third of the approach goes, as much turns right.
    assert world.robot("r0").command == pytest.approx((0.4 * 2 / 3, -0.4 / 3))


def test_a_drive_away_from_the_mate_passes_unchanged(
        avoiding: tuple[SimWorld, AvoidingAdapter]) -> None:
    world, adapter = avoiding
    adapter.drive(-0.3, 0.2)
    assert world.robot("r0").command == (-0.3, 0.2)
    adapter.drive(0.0, 0.0)
    assert world.robot("r0").command == (0.0, 0.0)


def test_hits_older_than_max_age_are_ignored(
        avoiding: tuple[SimWorld, AvoidingAdapter]) -> None:
    world, adapter = avoiding
    for _ in range(int(adapter.max_age / world.dt) + 1):  # 0.3 s pass, no new scan
        world.step()
    assert adapter.hits() == []
    adapter.drive(0.4, 0.0)
    assert world.robot("r0").command == (0.4, 0.0)


def test_only_obstacles_from_the_range_scanners_count() -> None:
    world = _world()
    r0, fm = world.robot("r0"), FocusedMap()
    fm._insert(WorldObject("o-cam", "obstacle", Point(3.2, 5.0), source="sensor:camera"))
    fm._insert(WorldObject("r1", "robot", Point(3.2, 5.0), source=RANGE_SOURCE))
    adapter = AvoidingAdapter(r0, fm, radius=0.15, gap=0.15)
    assert adapter.hits() == []
    fm._insert(WorldObject("o-b", "obstacle", Point(3.2, 5.1), source=RANGE_SOURCE))
    fm._insert(WorldObject("o-a", "obstacle", Point(3.2, 4.9), source=RANGE_SOURCE))
    assert adapter.hits() == [Point(3.2, 4.9), Point(3.2, 5.1)]  # by id


def test_a_robot_type_without_avoidance_drives_straight() -> None:
    world = _world(gap=0.0)
    r0, fm = world.robot("r0"), FocusedMap()
    _scan_into(r0, fm)
    adapter = AvoidingAdapter(r0, fm, radius=r0.kind.radius, gap=r0.kind.avoidance)
    assert adapter.hits()  # it sees the mate, and does not care
    adapter.drive(0.4, 0.0)
    assert r0.command == (0.4, 0.0)


def test_avoiding_robots_do_not_collide_head_on() -> None:
    """Both robots drive straight at each other, each through its own adapter,
    scanning every step: they pass without their bodies ever overlapping."""
    world = _world()
    adapters = {}
    for rid in ("r0", "r1"):
        robot = world.robot(rid)
        adapters[rid] = AvoidingAdapter(robot, FocusedMap(), radius=robot.kind.radius,
                                        gap=robot.kind.avoidance)
    closest = math.inf
    for _ in range(60):
        for rid, v in (("r0", (0.3, 0.0)), ("r1", (-0.3, 0.0))):
            _scan_into(world.robot(rid), adapters[rid].focused_map)
            adapters[rid].drive(*v)
        world.step()
        a, b = world.true_position("r0"), world.true_position("r1")
        closest = min(closest, math.dist(a, b))
    assert world.true_position("r0")[0] > world.true_position("r1")[0]  # they passed
    assert world.true_position("r0")[1] < 5.0 < world.true_position("r1")[1]  # each on its right
    assert closest >= 2 * 0.15 - 1e-3


def test_the_adapter_is_a_robot_adapter_that_delegates_the_rest(
        avoiding: tuple[SimWorld, AvoidingAdapter]) -> None:
    world, adapter = avoiding
    r0 = world.robot("r0")
    assert isinstance(adapter, RobotAdapter)
    assert adapter.robot_id == "r0" and adapter.sensors() is r0.sensors()
    assert adapter.state() == r0.state() and adapter.now() == r0.now()
    assert adapter.grip() is False  # no item in reach
    adapter.release()
    adapter.send(Message("ping", "r0", "r1", {}, sent_at=0.0))
    for _ in range(5):
        world.step()
    assert [m.kind for m in world.robot("r1").receive()] == ["ping"]
