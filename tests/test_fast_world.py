"""The fast simulated world against the reference: the same states, bit for bit.

``SimWorld(scenario, engine="fast")`` batches what ``engine="reference"``
does per body (physics, ground truth, camera, range scanners, radio range);
these tests hold the two to the same results in one process, on the same
input:

* step by step (:func:`test_fast_world_steps_as_the_reference`): the scaled
  foraging scenario with 2, 10 and 100 robots, a seeded script of drives
  (some too fast, some into the walls), grips, drops, support handshakes,
  deliveries and broadcasts applied to both worlds; every step the
  snapshots, events, velocities, camera frames and range scans are compared
  by ``repr`` (exact doubles, the sign of zero too);
* the culled ray cast, camera and grid against the reference functions on
  random layouts (hypothesis);
* whole runs: the real team on both worlds gives the same trace SHA-256.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mapfocus.bench.sim import scaled
from mapfocus.lang.scenario import (
    ItemsSpec,
    RangeSpec,
    RobotEntry,
    RobotType,
    Scenario,
    TeamSpec,
    load_scenario,
)
from mapfocus.model.messages import Message
from mapfocus.model.perception import CameraSpec
from mapfocus.model.space import Point
from mapfocus.robot.team import ENGINES as TEAM_ENGINES
from mapfocus.robot.team import Team, TeamOptions
from mapfocus.sim import run as sim_run
from mapfocus.sim import world as sim_world
from mapfocus.sim.physics import FastPhysics, Physics
from mapfocus.sim.radio import FastRadio, Radio
from mapfocus.sim.run import _header, _Loop, _Trace, load_team_rules
from mapfocus.sim.sensors import camera_frame, camera_frame_fast
from mapfocus.sim.world import ENGINES, SimWorld, cast_rays, cast_rays_fast

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "foraging.yaml"


def _scenario(robots: int, seed: int, *, loss: float = 0.0) -> Scenario:
    """The bench's scaled foraging scenario; with 2 robots, items all over (deliveries)."""
    sc = scaled(load_scenario(SCENARIO), robots)
    sc = dataclasses.replace(sc, seed=seed, radio=dataclasses.replace(sc.radio, loss=loss))
    if robots <= 4:
        spread = tuple((2.4 * i + 0.8, 2.4 * j + 0.8) for i in range(4) for j in range(4)
                       if (i, j) != (0, 0))
        sc = dataclasses.replace(sc, items=dataclasses.replace(sc.items, positions=spread,
                                                               count=len(spread)))
    return sc


# -- the engine switch ----------------------------------------------------------------
def test_the_engine_is_validated_and_kept() -> None:
    sc = _scenario(2, 1)
    assert ENGINES == TEAM_ENGINES == ("fast", "reference")  # one switch for both halves
    assert SimWorld(sc).engine == "fast"
    ref = SimWorld(sc, engine="reference")
    assert ref.engine == "reference"
    assert type(ref.physics) is Physics and type(ref.radio) is Radio
    fast = SimWorld(sc, engine="fast")
    assert isinstance(fast.physics, FastPhysics) and isinstance(fast.radio, FastRadio)
    with pytest.raises(ValueError, match=r"unknown engine 'quick'.*'fast', 'reference'"):
        SimWorld(sc, engine="quick")


# -- step by step -----------------------------------------------------------------------
class _Script:
    """Seeded commands, chosen from the reference world, given to every world alike.

    Even ranks carry: to the nearest free item, grip it, call their odd mate
    (a confirm, the mate's heartbeat three steps later: declared support),
    to home, release (a delivery, or a refused one if support is missing);
    now and then they drop their item on the way. Odd ranks follow their
    carrier. Any robot may bolt for a while at twice its top speed in a
    random direction (into walls: the clamp) and broadcast a beacon.
    """

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng([seed, 12])
        self.bolt: dict[str, tuple[int, float, float]] = {}
        self.later: list[tuple[int, str, Message]] = []
        self.calls = 0
        self.outcomes: list[bool] = []

    def act(self, worlds: list[SimWorld]) -> None:
        ref = worlds[0]
        robots = [r.robot_id for r in ref.robots]
        items = ref.item_states()
        x0, y0, x1, y1 = ref.home_box
        home = ((x0 + x1) / 2, (y0 + y1) / 2)
        now, rng = ref.tick, self.rng
        if now == 0:  # the robot nearest a wall makes for it (the clamp is tested)
            side_x, side_y = ref.scenario.arena.width, ref.scenario.arena.height
            gap, rid, a = min(min((x, r, math.pi), (side_x - x, r, 0.0), (y, r, -math.pi / 2),
                                  (side_y - y, r, math.pi / 2))
                              for r, (x, y) in ((r, ref.true_position(r)) for r in robots))
            top = ref.robot(rid).kind.max_speed  # asked for twice, it gets this
            self.bolt[rid] = (int(gap / (top * ref.dt)) + 20, a, 2 * top)
        for due, rid, msg in [m for m in self.later if m[0] <= now]:
            self.later.remove((due, rid, msg))
            for w in worlds:
                w.robot(rid).send(msg)
        for rank, rid in enumerate(robots):
            me = ref.robot(rid)
            x, y = ref.true_position(rid)
            top = me.kind.max_speed
            if rid not in self.bolt and rng.random() < (0.01 if rank % 2 else 0.002):
                a = float(rng.uniform(0, 2 * math.pi))
                self.bolt[rid] = (now + int(rng.integers(40, 200)), a, 2 * top)
            if rid in self.bolt:
                until, a, v = self.bolt[rid]
                if now >= until:
                    del self.bolt[rid]
                self._all(worlds, rid, "drive", v * math.cos(a), v * math.sin(a))
                continue
            if rng.random() < 0.02:
                beacon = Message("beacon", rid, None, {"n": int(rng.integers(100))}, now * ref.dt)
                for w in worlds:
                    w.robot(rid).send(beacon)
            if rank % 2:  # a mate follows its carrier
                cx, cy = ref.true_position(robots[rank - 1])
                far = math.hypot(cx - x, cy - y) > 0.6
                self._all(worlds, rid, "drive", *(_toward((x, y), (cx, cy), top) if far
                                                  else (0.0, 0.0)))
                continue
            if me.held is None:
                free = [(math.hypot(ix - x, iy - y), i) for i, (ix, iy, h) in items.items()
                        if h is None]
                if not free:
                    self._all(worlds, rid, "drive", 0.0, 0.0)
                    continue
                d, item = min(free)
                if d <= me.kind.radius + 0.15:  # the gripper's reach
                    self._all(worlds, rid, "drive", 0.0, 0.0)
                    if self._all(worlds, rid, "grip") and rank + 1 < len(robots):
                        self._call(worlds, rid, robots[rank + 1], item, now)
                else:
                    ix, iy, _ = items[item]
                    self._all(worlds, rid, "drive", *_toward((x, y), (ix, iy), top))
                continue
            ix, iy, _ = items[me.held]
            if ref.in_home(ix, iy) or rng.random() < 0.01:
                self._all(worlds, rid, "release")
            self._all(worlds, rid, "drive", *_toward((x, y), home, top))

    def _call(self, worlds: list[SimWorld], holder: str, mate: str, item: str,
              now: int) -> None:
        self.calls += 1
        call = f"{holder}/{self.calls}"
        for w in worlds:
            w.robot(holder).send(Message("confirm", holder, mate, {"call": call,
                                                                  "concerns": item}))
        self.later.append((now + 3, mate, Message("heartbeat", mate, holder, {"call": call})))

    def _all(self, worlds: list[SimWorld], rid: str, what: str, *args: float) -> Any:
        out = [getattr(w.robot(rid), what)(*args) for w in worlds]
        assert all(o == out[0] for o in out), (what, rid, out)
        return out[0]


def _toward(a: tuple[float, float], b: tuple[float, float], speed: float) -> tuple[float, float]:
    d = math.hypot(b[0] - a[0], b[1] - a[1])
    return (0.0, 0.0) if d == 0 else ((b[0] - a[0]) / d * speed, (b[1] - a[1]) / d * speed)


def _observe(world: SimWorld, frames: bool) -> tuple[str, list[str]]:
    """Everything the two engines must agree on, as exact reprs; and the events."""
    ph = world.physics
    events = world.take_events()
    seen: dict[str, Any] = {
        "snapshot": world.snapshot(), "events": events,
        "robots": [(r.robot_id, ph.robot_position(r.robot_id), ph.robot_velocity(r.robot_id),
                    tuple(ph._robots[r.robot_id][0].position), r.heading, r.held, r.refused,
                    r.fix) for r in world.robots],
        "bodies": [(i, tuple(b.position), tuple(b.velocity), b.angular_velocity, b.angle)
                   for i, (b, _) in ph._items.items()],
        "items": [(i, ph.item_position(i)) for i in ph.item_ids()],
        "scans": sorted((r.robot_id, world.range_scan(r.robot_id)) for r in world.robots),
        "counts": (world.violations, len(world.delivered), world.radio.sent,
                   world.radio.deliveries, world.radio.lost),
    }
    if frames:
        frame = camera_frame if world.engine == "reference" else camera_frame_fast
        seen["frames"] = [frame(r) for r in world.robots if r.kind.camera is not None]
    return repr(seen), events


def _at_a_wall(world: SimWorld) -> int:
    """Robots pressed against a wall (held there by the clamp), now."""
    w, h = world.scenario.arena.width, world.scenario.arena.height
    n = 0
    for r in world.robots:
        x, y = world.true_position(r.robot_id)
        rad = r.kind.radius
        n += x in (rad, w - rad) or y in (rad, h - rad)
    return n


def _differential(robots: int, seed: int, steps: int, *, frames_every: int = 1,
                  loss: float = 0.0) -> list[str]:
    sc = _scenario(robots, seed, loss=loss)
    worlds = [SimWorld(sc, engine="reference"), SimWorld(sc, engine="fast")]
    script = _Script(seed)
    walls = 0
    events: list[str] = []
    for step in range(steps):
        script.act(worlds)
        for w in worlds:
            w.step()
        frames = step % frames_every == 0
        (ref, happened), (fast, _) = (_observe(w, frames) for w in worlds)
        assert ref == fast, f"{robots} robots, seed {seed}: the engines differ at step {step + 1}"
        walls += _at_a_wall(worlds[0])
        events += happened
    assert walls > 0, "no robot was held at a wall: the clamp went untested"
    return events


@pytest.mark.parametrize(("robots", "seed", "steps", "loss", "all_pairs"),
                         [(2, 1, 700, 0.0, 0), (2, 3, 400, 0.3, None), (10, 1, 300, 0.0, None),
                          (10, 3, 200, 0.3, 0)])
def test_fast_world_steps_as_the_reference(robots: int, seed: int, steps: int, loss: float,
                                           all_pairs: int | None,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    # Each size with both fast casts: the culled numpy rays (all_pairs 0) and the
    # small team's plain-Python rays (the default for these sizes).
    if all_pairs is not None:
        monkeypatch.setattr(sim_world, "_ALL_PAIRS", all_pairs)
    events = _differential(robots, seed, steps, loss=loss)
    for kind in ("grip ", "release ", "send ", "refuse move "):
        assert any(e.startswith(kind) for e in events), kind
    if (robots, seed) == (2, 1):
        assert any(e.startswith("home ") for e in events)  # a delivery
    if robots > 4:  # the scaled scenarios' radio has a range: the culled test
        assert any(e.endswith("(range)") for e in events)
    if loss:
        assert any(e.endswith("(loss)") for e in events)


@pytest.mark.slow
def test_fast_world_steps_as_the_reference_with_100_robots() -> None:
    events = _differential(100, 1, 60, frames_every=10)
    assert any(e.startswith("grip ") for e in events)
    assert any(e.endswith("(range)") for e in events)


def test_a_copied_fast_world_steps_as_the_original() -> None:
    """``bench sim`` steps deep copies (its floors): a copy maps pymunk's new bodies again."""
    sc = _scenario(10, 2)
    world = SimWorld(sc, engine="fast")
    script = _Script(2)
    for _ in range(40):
        script.act([world])
        world.step()
    twin = copy.deepcopy(world)
    for _ in range(20):
        script.act([world, twin])
        world.step()
        twin.step()
        assert _observe(world, True)[0] == _observe(twin, True)[0]


# -- the culled functions on random layouts ---------------------------------------------
_coords = st.floats(0.0, 6.0, allow_nan=False, allow_infinity=False)
_disc = st.tuples(_coords, _coords, st.floats(-4.0, 4.0), st.sampled_from([0, 1, 2]))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(_disc, min_size=1, max_size=40))
def test_the_culled_rays_are_the_reference_rays(discs: list[tuple[float, float, float, int]]
                                                ) -> None:
    """Robots of three kinds (radius, ray count and range differ), anywhere,
    overlapping too (a ray from inside another disc), in a cluster or apart."""
    kinds = [SimpleNamespace(radius=0.15, range=RangeSpec(count=12, range=1.0)),
             SimpleNamespace(radius=0.4, range=RangeSpec(count=7, range=2.5)),
             SimpleNamespace(radius=0.05, range=RangeSpec(count=12, range=0.3))]
    ph = FastPhysics(width=6, height=6, dt=0.05, cell=1.0)
    robots = []
    for k, (x, y, heading, kind) in enumerate(discs):
        rid = f"r{k:02d}"
        ph.add_robot(rid, (x, y), radius=kinds[kind].radius, mass=1.0)
        robots.append(SimpleNamespace(robot_id=rid, kind=kinds[kind], heading=heading))
    world: Any = SimpleNamespace(robots=tuple(robots), physics=ph,
                                 true_position=ph.robot_position)
    reference = repr(sorted(cast_rays(world).items()))
    assert repr(sorted(cast_rays_fast(world, all_pairs=0).items())) == reference  # culled
    assert repr(sorted(cast_rays_fast(world, all_pairs=10**6).items())) == reference  # few
    assert repr(sorted(cast_rays_fast(world).items())) == reference


@settings(max_examples=300, deadline=None)
@given(st.floats(0.0, 0.5), st.floats(0.0, 0.5), st.floats(0.0, 3.0), st.floats(-4.0, 4.0),
       st.floats(-1e-5, 1e-5), st.integers(1, 16), st.integers(0, 15), st.booleans())
def test_the_rays_toward_a_disc_keep_every_hit(ri: float, rj: float, gap: float, heading: float,
                                               nudge: float, count: int, k: int,
                                               graze: bool) -> None:
    """Every ray the reference's formula finds a hit for is among
    ``_rays_toward``'s, most of all the grazing ones: ray ``k`` aimed at the
    edge of the other disc (``asin(rj / D)`` off its centre), give or take a
    hair, or at the centre."""
    k %= count
    step = 2 * math.pi / count
    dist = ri + rj + gap
    angle = float((np.array([[heading]]) + 2 * math.pi * np.arange(count)[None, :] / count)[0, k])
    off = math.asin(min(1.0, rj / dist)) if graze and dist > 0 else 0.0
    phi = angle + off + nudge
    ux, uy = dist * math.cos(phi), dist * math.sin(phi)
    dx, dy = math.cos(angle), math.sin(angle)
    ocx, ocy = ux - ri * dx, uy - ri * dy
    b = dx * ocx + dy * ocy
    disc = b * b - ((ocx * ocx + ocy * ocy) - rj * rj)
    hit = disc >= 0 and (b - math.sqrt(disc) >= 0 or b + math.sqrt(disc) >= 0)
    if hit:
        assert k in sim_world._rays_toward(ux, uy, ri, rj, heading, step, count)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.integers(0, 24 * 24 - 1), min_size=2, max_size=60, unique=True),
       st.data())
def test_the_culled_camera_frame_is_the_reference_frame(cells: list[int], data: Any) -> None:
    """Robots and items on random lattice points; random headings, GPS fixes,
    camera ranges and fields of view; some items held, some moved after the
    grid was made (a held item placed, one dropped elsewhere, one delivered)."""
    split = data.draw(st.integers(1, len(cells) - 1))
    at = [(0.2 + 0.4 * (c % 24), 0.2 + 0.4 * (c // 24)) for c in cells]
    reach = data.draw(st.floats(0.5, 6.0))
    fov = data.draw(st.one_of(st.none(), st.floats(0.1, 2 * math.pi)))
    bot = RobotType("bot", camera=CameraSpec(range=reach, fov=fov))
    sc = Scenario("cam", robot_types={"bot": bot},
                  team=TeamSpec(members=tuple(RobotEntry(f"r{k}", "bot", p, 0.0)
                                              for k, p in enumerate(at[:split]))),
                  items=ItemsSpec(positions=tuple(at[split:])))
    world = SimWorld(sc, engine="fast")
    for r in world.robots:
        r.heading = data.draw(st.floats(-math.pi, math.pi))
        x, y = world.true_position(r.robot_id)
        r.fix = Point(x + data.draw(st.floats(-0.5, 0.5)), y + data.draw(st.floats(-0.5, 0.5)))

    def same() -> None:
        for r in world.robots:
            assert repr(camera_frame_fast(r)) == repr(camera_frame(r))

    same()  # builds the grid
    items = world.physics.item_ids()
    holders = world.robots[: min(len(items), 3)]
    for r, item in zip(holders, items, strict=False):  # held now, placed in front of its holder
        r.held, world._holder[item] = item, r.robot_id
        world.physics.hold(item)
        world.physics.place(item, r.front())
    same()
    if holders:  # the first holder drops its item far off; the second's is delivered
        first = holders[0]
        dropped = first.held
        assert dropped is not None
        first.held = None
        del world._holder[dropped]
        world.physics.drop(dropped, (data.draw(st.floats(0.1, 9.5)),
                                     data.draw(st.floats(0.1, 9.5))))
    if len(holders) > 1 and holders[1].held is not None:
        gone = holders[1].held
        holders[1].held = None
        del world._holder[gone]
        world.physics.remove_item(gone)
    same()


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-1.0, 30.0), st.floats(-1.0, 30.0)), min_size=1,
                max_size=50),
       st.tuples(st.floats(-5.0, 35.0), st.floats(-5.0, 35.0)), st.floats(0.0, 12.0),
       st.floats(0.3, 8.0))
def test_the_grid_misses_nobody_within_reach(points: list[tuple[float, float]],
                                             query: tuple[float, float], reach: float,
                                             cell: float) -> None:
    ph = FastPhysics(width=30, height=30, dt=0.05, cell=cell)
    for k, p in enumerate(points):
        if k % 2:
            ph.add_item(f"i{k}", p, radius=0.1, mass=1.0)
        else:
            ph.add_robot(f"r{k}", p, radius=0.1, mass=1.0)
    items, robots = ph.near(query[0], query[1], reach)
    assert items == sorted(items, key=lambda i: int(i[1:]))  # in the order of adding
    assert robots == sorted(robots, key=lambda i: int(i[1:]))
    for k, (x, y) in enumerate(points):
        if math.hypot(x - query[0], y - query[1]) <= reach:
            assert (f"i{k}" in items) if k % 2 else (f"r{k}" in robots)
    rows = ph.near_rows(query[0], query[1], reach)  # the same bodies, with their positions
    assert rows == ([(i, *ph.item_position(i)) for i in items],
                    [(r, *ph.robot_position(r)) for r in robots])
    ph.add_item("late", query, radius=0.1, mass=1.0)  # after the grid was made
    assert "late" in ph.near(query[0], query[1], reach)[0]


@pytest.mark.parametrize("placed", [1.0, 0.4])
def test_the_fast_physics_steps_as_the_reference(placed: float) -> None:
    """Pushed items, robots against the walls, holds, drops, places outside the
    arena (clamped) and removals, on the physics alone, 300 steps. With
    ``placed`` < 1 a held item is placed at some steps only: the fast clamp
    checks held items only when they moved, the reference at every step."""
    rng = np.random.default_rng(5)
    starts = rng.uniform(0.5, 5.5, (32, 2))
    engines: list[Physics] = [Physics(width=8, height=6, dt=0.05),
                              FastPhysics(width=8, height=6, dt=0.05)]
    for ph in engines:
        for k, p in enumerate(starts):
            if k < 20:
                ph.add_item(f"i{k}", (float(p[0]), float(p[1])), radius=0.1, mass=0.5)
            else:
                ph.add_robot(f"r{k}", (float(p[0]), float(p[1])), radius=0.15, mass=5.0)
    ref, fast = engines
    held: list[str] = []
    walls = 0
    for _ in range(300):
        for k in range(20, 32):
            v = rng.normal(0, 0.8, 2)
            for ph in engines:
                ph.set_velocity(f"r{k}", float(v[0]), float(v[1]))
        u, items = rng.random(), ref.item_ids()
        if u < 0.05 and items:
            item = items[int(rng.integers(len(items)))]
            if item not in held:
                held.append(item)
                for ph in engines:
                    ph.hold(item)
        elif u < 0.1 and held:
            item, p = held.pop(0), rng.uniform(0.1, 5.9, 2)
            for ph in engines:
                ph.drop(item, (float(p[0]), float(p[1])))
        elif u < 0.12 and items:
            item = items[int(rng.integers(len(items)))]
            held = [h for h in held if h != item]
            for ph in engines:
                ph.remove_item(item)
        for item in held:
            p = rng.uniform(-0.5, 8.5, 2)
            if placed < 1.0 and rng.random() >= placed:
                continue
            for ph in engines:
                ph.place(item, (float(p[0]), float(p[1])))
        for ph in engines:
            ph.step()
        walls += sum(x in (0.15, 8 - 0.15) or y in (0.15, 6 - 0.15)
                     for x, y in map(ref.robot_position, ref._robots))

        def state(ph: Physics) -> str:
            return repr([(r, ph.robot_position(r), ph.robot_velocity(r)) for r in ph._robots]
                        + [(i, ph.item_position(i), tuple(b.position), tuple(b.velocity),
                            b.angular_velocity, b.angle) for i, (b, _) in ph._items.items()])
        assert state(ref) == state(fast)
        assert isinstance(fast, FastPhysics)  # its items in one pass: the same rows
        assert repr(fast.item_rows()) == repr([(i, *ref.item_position(i)) for i in ref.item_ids()])
    assert walls > 0, "no robot was held at a wall: the clamp went untested"


def test_the_batch_exchange_changes_nothing() -> None:
    """``FastPhysics.exchange`` (bench sim's floor of the layer's I/O) reads
    and writes the space and leaves every body as it was."""
    engines = [FastPhysics(width=6, height=6, dt=0.05) for _ in range(2)]
    for ph in engines:
        ph.add_robot("r0", (1.0, 1.0), radius=0.15, mass=5.0)
        for k in range(5):
            ph.add_item(f"i{k}", (1.3 + 0.25 * k, 1.0), radius=0.1, mass=0.5)
    exchanged, plain = engines
    for step in range(60):
        for ph in engines:
            ph.set_velocity("r0", 0.6, 0.1 * (step % 3))
        exchanged.exchange()
        for ph in engines:
            ph.step()
        exchanged.exchange()
        assert exchanged._xs == plain._xs and exchanged._ys == plain._ys
    assert exchanged.item_position("i0") != (1.3, 1.0)  # the robot pushed it


# -- whole runs -------------------------------------------------------------------------
def _trace_sha(sc: Scenario, limit: float, engine: str) -> tuple[str, int]:
    """run_scenario's loop and trace, the team on its reference engine, the world on ``engine``."""
    world = SimWorld(sc, engine=engine)
    team = Team.build(load_team_rules(sc), world, seed=sc.seed,
                      options=TeamOptions.for_scenario(sc, engine="reference"))
    trace = _Trace(None)
    trace.write(_header(sc, world, limit))  # as run_scenario's header: the limit used
    loop = _Loop(team, world, trace)
    while not world.complete and world.now < limit - sc.dt * 1e-6:
        loop.step()
    return trace.digest.hexdigest(), world.tick


@pytest.mark.slow
def test_whole_runs_give_the_same_trace() -> None:
    # Only the world swapped (tests/test_engines.py swaps whole engines, at more seeds).
    sc = dataclasses.replace(load_scenario(SCENARIO), seed=2)
    ref, fast = (_trace_sha(sc, 40.0, e) for e in ("reference", "fast"))
    assert fast == ref and ref[1] == 800


def test_run_scenario_builds_its_world_on_either_engine(monkeypatch: pytest.MonkeyPatch) -> None:
    """The same short run through ``run_scenario`` with its world swapped for
    each engine's (the team as run_scenario makes it): one trace."""
    sc = load_scenario(SCENARIO).with_overrides(robots=2)
    digests = []
    for engine in ENGINES:
        made: list[SimWorld] = []

        # run_scenario may pass its own engine: this world's is the test's.
        def world(scenario: Scenario, _engine: str = engine,
                  _made: list[SimWorld] = made, **_: object) -> SimWorld:
            _made.append(SimWorld(scenario, engine=_engine))
            return _made[-1]
        monkeypatch.setattr(sim_run, "SimWorld", world)
        digests.append(sim_run.run_scenario(sc, time_limit=5.0).trace_sha256)
        assert made and made[0].engine == engine
    assert digests[0] == digests[1]
