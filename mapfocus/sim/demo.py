"""``mapfocus demo``: the Map Focus data flow on one robot, in simulated time.

A robot (``r1``) wanders a 10 m x 10 m arena with items scattered at random
(seeded) and four other robots crossing it. Its sensors run in parallel,
each at its own rate, in the deterministic simulated runtime:

* a camera (field of view 90 deg, 3 m, every 0.2 s, 0.2 s interpretation)
  that recognises items, the home area and robots;
* 12 range scanners (every 20 ms, 1 ms) that measure other robots within 1 m;
* a radio that receives the other robots' help calls (communications located
  EVERYWHERE) and intentions ("I am going to item i-7").

The World Modeler turns readings into world-model objects; the Map Focuser
(every 50 ms) filters them by the rule file's metrics. Every simulated second
the demo prints the sizes of the world model and of the focused map, and at
the end the focused map itself. No physics here: the foraging simulation on
pymunk comes with ``mapfocus run``.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mapfocus.focus.focuser import MapFocuser
from mapfocus.lang.rules import RuleSet, load_rules, load_rules_text
from mapfocus.model.modeler import Op, SensorProcessor, Upsert, WorldModeler
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point, angle_diff, bearing, distance2d
from mapfocus.model.worldmodel import Snapshot
from mapfocus.model.worldobject import WorldObject
from mapfocus.runtime.simulated import SimulatedRuntime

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
    """r1's controller: random waypoints (seeded); an entity of the runtime."""

    name, period = "controller", 0.05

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


@dataclass
class Camera:
    """Recognises items, home and robots in a 90 deg, 3 m cone; slow to interpret."""

    arena: Arena
    robot: Wanderer
    name: str = "camera"
    period: float = 0.2
    latency: float = 0.2

    def read(self, t: float) -> list[tuple[str, str, Point]]:
        s = self.robot.state
        seen = [("item", i, p) for i, p in self.arena.items.items()]
        seen += [("robot", r, self.arena.other_at(r, t)) for r in self.arena.others]
        seen.append(("home", "home", self.arena.home))
        return [(k, i, p) for k, i, p in seen
                if distance2d(s.pose, p) <= 3.0
                and angle_diff(bearing(s.pose, p), s.heading) <= math.radians(45)]

    def interpret(self, reading: list[tuple[str, str, Point]], world: Snapshot,
                  t: float) -> Iterable[Op]:
        return [Upsert(WorldObject(i, k, p, timestamp=t, source="sensor:camera"))
                for k, i, p in reading]


@dataclass
class RangeScanners:
    """12 range scanners: other robots within 1 m (not walls); fast."""

    arena: Arena
    robot: Wanderer
    name: str = "range"
    period: float = 0.02
    latency: float = 0.001

    def read(self, t: float) -> list[tuple[str, Point]]:
        pose = self.robot.state.pose
        return [(r, p) for r in self.arena.others
                if distance2d(pose, p := self.arena.other_at(r, t)) <= 1.0]

    def interpret(self, reading: list[tuple[str, Point]], world: Snapshot,
                  t: float) -> Iterable[Op]:
        return [Upsert(WorldObject(r, "robot", p, timestamp=t, source="sensor:range"))
                for r, p in reading]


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
    arena = Arena.random(seed)
    robot = Wanderer(seed)
    modeler = WorldModeler(types=rules.types)
    focuser = MapFocuser(modeler.view, cfg, lambda: robot.state, period=0.05)
    reporter = Reporter(modeler, focuser)
    events: Counter[str] = Counter()
    focuser.focused_map.subscribe(lambda e: events.update([e.kind]))
    sensors: list[SensorProcessor] = [Camera(arena, robot), RangeScanners(arena, robot),
                                      Radio(arena, seed)]
    runtime = SimulatedRuntime(modeler, sensors, [robot, focuser, reporter])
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
