"""``mapfocus demo``: the Map Focus data flow on one robot, in simulated time.

A robot (``r1``) wanders a 10 m x 10 m arena with items scattered at random
(seeded) and four other robots crossing it. Its sensors run in parallel,
each at its own rate, in the deterministic simulated runtime:

* a camera (field of view 90 deg, 3 m, every 0.2 s, 0.2 s interpretation)
  that recognises items, the home area and robots;
* 12 range scanners (every 20 ms, 1 ms) that measure other robots within 1 m;
* a radio that receives the other robots' help calls (communications located
  EVERYWHERE) and intentions ("I am going to item i-7").

The arena is a :class:`DemoWorld`, a :class:`~mapfocus.model.world.World`
stepped by the runtime as a periodic entity (each step moves ``r1`` one
controller period); its robot is a :class:`DemoRobot`, which senses but takes
no commands (it is a :class:`~mapfocus.model.world.SensingRobot`, not a
:class:`~mapfocus.robot.adapter.RobotAdapter`: no behaviour tree drives it).
The camera and range scanners are the model layer's
(:mod:`mapfocus.model.perception`): this module gives them only what they
acquire.

The World Modeler turns readings into world-model objects; the Map Focuser
(every 50 ms) filters them by the rule file's metrics. Every simulated second
the demo prints the sizes of the world model and of the focused map, and at
the end the focused map itself. No physics here: the foraging simulation on
pymunk comes with ``mapfocus run``.

>>> world = DemoWorld(Arena.random(seed=1), seed=1)
>>> [r.robot_id for r in world.robots], [s.name for s in world.robot("r1").sensors()]
(['r1'], ['camera', 'range', 'radio'])
>>> world.step(); world.now, world.robot("r1").state().pose != Point(5.0, 5.0)
(0.05, True)
"""

from __future__ import annotations

import math
import os
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mapfocus.focus.focuser import MapFocuser
from mapfocus.lang.rules import RuleSet, load_rules, load_rules_text
from mapfocus.model.modeler import Op, SensorProcessor, Upsert, WorldModeler
from mapfocus.model.perception import Camera, CameraSpec, Frame, RangeScanners, Sighting
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point, angle_diff, bearing, distance2d
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.runtime.simulated import SimulatedRuntime

__all__ = ["DEFAULT_RULES", "Arena", "DemoRobot", "DemoWorld", "Radio", "Reporter", "Wanderer",
           "run_demo"]

ARENA = 10.0
SPEED = 0.5
DEFAULT_RULES = """
version: 1
kind: rules
focus:
  metrics:
    item: {all: [{radius: {distance: 2.5, dims: 2}}, {ttl: 30}]}
    robot: {radius: {distance: 2.0, dims: 2}}
    home: everywhere
    intention:
      any: [{addressed_to_me: {broadcast: false}}, {concerns_within: {radius: 2.0}},
            concerns_partner]
    communication: {all: [everywhere, {ttl: 10}]}
"""


@dataclass
class Arena:
    """Ground truth: items, the home area, and the other robots' straight paths."""

    items: dict[str, Point]
    home: Point
    others: dict[str, tuple[Point, float]]  # start, heading

    @classmethod
    def random(cls, seed: int, n_items: int = 30, n_others: int = 4) -> Arena:
        rng = np.random.default_rng(seed)
        xy = rng.uniform(0.5, ARENA - 0.5, size=(n_items, 2)).tolist()
        items = {f"i-{k}": Point(x, y) for k, (x, y) in enumerate(xy)}
        others = {
            f"r{k + 2}": (Point(*rng.uniform(1, ARENA - 1, 2).tolist()),
                          float(rng.uniform(-math.pi, math.pi)))
            for k in range(n_others)
        }
        return cls(items, Point(0.75, 0.75), others)

    def other_at(self, rid: str, t: float) -> Point:
        """Straight motion at SPEED, reflected by the walls (a triangle wave)."""
        start, heading = self.others[rid]
        return Point(_bounce(start.x + SPEED * t * math.cos(heading)),
                     _bounce(start.y + SPEED * t * math.sin(heading)))


def _bounce(v: float) -> float:
    v = math.fmod(abs(v), 2 * ARENA)
    return 2 * ARENA - v if v > ARENA else v


class Wanderer:
    """r1's controller: random waypoints (seeded), one move per ``period``."""

    period = 0.05

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed + 1000)
        self.state = RobotState("r1", Point(5.0, 5.0), heading=0.0)
        self.goal = self._waypoint()

    def _waypoint(self) -> Point:
        return Point(*self.rng.uniform(0.5, ARENA - 0.5, 2).tolist())

    def step(self, t: float) -> None:
        p = self.state.pose
        if distance2d(p, self.goal) < 0.2:
            self.goal = self._waypoint()
        h = bearing(p, self.goal)
        d = SPEED * self.period
        self.state = RobotState("r1", Point(p.x + d * math.cos(h), p.y + d * math.sin(h)),
                                heading=h, time=t)


#: The demo camera: 90 deg, 3 m, a frame every 0.2 s taking 0.2 s to
#: interpret; it forgets nothing.
CAMERA = CameraSpec(period=0.2, latency=0.2, range=3.0, fov=math.radians(90), forget=())


class DemoRobot:
    """r1 as its world's robot: a camera, 12 range scanners and a radio, and its
    own state. It takes no commands: it wanders (:class:`Wanderer`)."""

    robot_id = "r1"

    def __init__(self, world: DemoWorld, seed: int) -> None:
        self.world = world
        self.controller = Wanderer(seed)
        self._sensors: tuple[SensorProcessor, ...] = (
            Camera(CAMERA, self._frame),
            RangeScanners(self.robot_id, self._near, period=0.02, latency=0.001),
            Radio(world.arena, seed))

    def sensors(self) -> Sequence[SensorProcessor]:
        """Camera, range scanners and radio, in that order."""
        return self._sensors

    def state(self) -> RobotState:
        return self.controller.state

    def now(self) -> float:
        return self.world.now

    def _frame(self, t: float) -> Frame:
        """Items, robots and home within the camera's 3 m and 45 deg either side."""
        s, arena = self.controller.state, self.world.arena
        seen = [Sighting("item", i, p) for i, p in arena.items.items()]
        seen += [Sighting("robot", r, arena.other_at(r, t)) for r in arena.others]
        seen.append(Sighting("home", "home", arena.home))
        return Frame(s.pose, s.heading, tuple(
            x for x in seen if distance2d(s.pose, x.location) <= CAMERA.range
            and angle_diff(bearing(s.pose, x.location), s.heading) <= math.radians(45)))

    def _near(self, t: float) -> tuple[Sighting, ...]:
        """The other robots within 1 m (not walls)."""
        pose, arena = self.controller.state.pose, self.world.arena
        return tuple(Sighting("robot", r, p) for r in arena.others
                     if distance2d(pose, p := arena.other_at(r, t)) <= 1.0)


class DemoWorld:
    """The demo's arena with r1 in it, as a :class:`~mapfocus.model.world.World`.

    A periodic entity of the runtime (``period`` = r1's controller period):
    each :meth:`step` moves r1 one period; the other robots' paths are
    functions of time (:meth:`Arena.other_at`).
    """

    name = "demo-world"

    def __init__(self, arena: Arena, seed: int) -> None:
        self.arena = arena
        self._r1 = DemoRobot(self, seed)
        self.period = self._r1.controller.period
        self._tick = 0

    @property
    def robots(self) -> tuple[DemoRobot, ...]:
        return (self._r1,)

    def robot(self, robot_id: str) -> DemoRobot:
        if robot_id != self._r1.robot_id:
            raise KeyError(robot_id)
        return self._r1

    @property
    def now(self) -> float:
        """Simulated time: ``steps * period``."""
        return self._tick * self.period

    def step(self, t: float | None = None) -> None:
        """Move r1 one period; ``t`` (from a runtime) must be :attr:`now`."""
        if t is not None and abs(t - self.now) > self.period / 2:
            raise ValueError(f"the world is at {self.now} s, stepped at {t} s")
        self._r1.controller.step(self.now if t is None else t)
        self._tick += 1


@dataclass
class Radio:
    """Help calls and intentions from the other robots (a seeded schedule)."""

    arena: Arena
    seed: int
    name: str = "radio"
    period: float = 0.1
    latency: float = 0.0
    _rng: Any = field(init=False, default=None)
    _count: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed + 2000)

    def read(self, t: float) -> list[WorldObject] | None:
        if self._rng.random() > 0.05:  # about one message every 2 s
            return None
        sender = str(self._rng.choice(sorted(self.arena.others)))
        item = str(self._rng.choice(sorted(self.arena.items)))
        self._count += 1
        if self._rng.random() < 0.5:
            attrs = {"sender": sender, "kind": "help", "addressee": "*", "concerns": item}
            return [WorldObject(f"msg-{self._count}", "communication", EVERYWHERE, attrs,
                                timestamp=t, source=f"robot:{sender}")]
        attrs = {"sender": sender, "kind": "go_to_item", "concerns": item}
        return [WorldObject(f"intention-{sender}", "intention", EVERYWHERE, attrs,
                            timestamp=t, source=f"robot:{sender}")]

    def interpret(self, reading: list[WorldObject], world: Snapshot, t: float) -> Iterable[Op]:
        return [Upsert(o) for o in reading]


@dataclass
class Reporter:
    """Samples the sizes of the world model and of the focused map every second."""

    modeler: WorldModeler
    focuser: MapFocuser
    name: str = "reporter"
    period: float = 1.0
    rows: list[tuple[float, int, int, str]] = field(default_factory=list)

    def step(self, t: float) -> None:
        by_type = Counter(o.type for o in self.focuser.focused_map)
        summary = " ".join(f"{k}={v}" for k, v in sorted(by_type.items()))
        self.rows.append((t, len(self.modeler.view), len(self.focuser.focused_map), summary))


def _rules(rules_path: str | None) -> RuleSet:
    if rules_path is not None:
        return load_rules(rules_path)
    shipped = os.path.join("rules", "focus.yaml")
    return load_rules(shipped) if os.path.isfile(shipped) else load_rules_text(DEFAULT_RULES)


def run_demo(*, rules_path: str | None = None, seed: int = 1, duration: float = 20.0,
             focus: str = "on", strength: float | None = None) -> str:
    """Run the demo and return its printed report."""
    rules = _rules(rules_path)
    cfg = rules.focus if strength is None else rules.focus.with_strength(strength)
    cfg = cfg.switched_off() if focus == "off" else cfg.switched_on()
    world = DemoWorld(Arena.random(seed), seed)
    r1 = world.robot("r1")
    modeler = WorldModeler(types=rules.types)
    focuser = MapFocuser(modeler.view, cfg, r1.state, period=0.05)
    reporter = Reporter(modeler, focuser)
    events: Counter[str] = Counter()
    focuser.focused_map.subscribe(lambda e: events.update([e.kind]))
    # The world first: at each instant it moves r1 before the focuser looks.
    runtime = SimulatedRuntime(modeler, r1.sensors(), [world, focuser, reporter])
    runtime.run_until(duration + 1e-9)
    return _report(rules, cfg.off, strength, seed, reporter, focuser, events, runtime)


def _report(rules: RuleSet, off: bool, strength: float | None, seed: int, reporter: Reporter,
            focuser: MapFocuser, events: Counter[str], runtime: SimulatedRuntime) -> str:
    focus_desc = "off" if off else f"on (strength {1.0 if strength is None else strength:g})"
    lines = [f"mapfocus demo: rules {rules.path}, seed {seed}, focus {focus_desc}",
             f"{'t (s)':>6} {'world model':>12} {'focused map':>12}  focused by type"]
    lines += [f"{t:6.1f} {wm:12d} {fm:12d}  {s}" for t, wm, fm, s in reporter.rows]
    kinds = Counter(e.kind for e in runtime.trace)
    lines.append(
        f"sensor readings applied: {kinds['apply']} (dropped while busy: {kinds['drop']}); "
        f"focused-map events: {events['insert']} inserts, {events['update']} updates, "
        f"{events['delete']} deletes"
    )
    state = focuser.current_state()
    lines.append(f"focused map of r1 at ({state.pose.x:.2f}, {state.pose.y:.2f}):")
    for obj in sorted(focuser.focused_map, key=lambda o: (o.type, o.id)):
        where = "EVERYWHERE" if obj.location is EVERYWHERE else (
            f"({obj.location.x:5.2f}, {obj.location.y:5.2f})  "  # type: ignore[union-attr]
            f"{distance2d(obj.location, state.pose):4.2f} m")
        lines.append(f"  {obj.type:13} {obj.id:14} {where}  seen {obj.timestamp:5.2f} s"
                     f" by {obj.source}")
    return "\n".join(lines)
