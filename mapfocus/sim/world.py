"""The simulated arena of a scenario: ground truth, task rules and the robots' adapters.

:class:`SimWorld` builds a :class:`~mapfocus.lang.scenario.Scenario` on
:class:`~mapfocus.sim.physics.Physics` (pymunk, fixed step ``dt``): walls,
the home area in a corner, the items and robots laid out from the seed, the
radio (:class:`~mapfocus.sim.radio.Radio`). It is a
:class:`~mapfocus.model.world.World` and each robot is a :class:`SimRobot`, a
:class:`~mapfocus.robot.adapter.RobotAdapter`, so the same team pipeline that
runs on the scripted backend runs here (:class:`~mapfocus.robot.team.Team`).

The task rules are the simulation's, not the robots' goodwill
(:mod:`mapfocus.sim.support`): a robot may grasp an item alone, but while
it holds an item fewer mates with a standing declaration of support than
the carry rule needs (``task.supporters``, 1 by default) are within the
support radius of, its drive is refused (it cannot move the item), and
releasing it in the home area is refused (the gripper stays closed). Which
messages declare support and end it is the scenario's too (``task:``, see
:class:`~mapfocus.lang.scenario.TaskSpec`). A
robot of a type without a gripper (``gripper: none``) that tries to catch an
item is refused too (it holds nothing). Each refused attempt is counted once
(a refused move lasts until the robot stops asking, or support comes; a
refused catch until the robot lets a step pass without trying). A
supported item released in the home area is delivered: counted and
removed; the mission is complete when no item is left.

Dynamic items (a scenario's ``dynamic_items:``): after every step, each
free item (on the floor, held by no robot, not inside the home area) is
taken away (``vanish``) or moved to a free place drawn uniformly in the
arena (``relocate``: inside the items' margin, outside the home area, clear
of every robot and item) with the declared rates, per item per second; the
trace records each (``vanish i3``, ``relocate i3 (x, y) -> (x', y')``). A
vanished item is gone for good, so the mission is complete when every item
is home or gone. Nothing tells the robots: a world model keeps an item where
it was seen until its camera sees that place empty (the camera's forgetting,
:class:`~mapfocus.model.perception.Camera`), or sees the item elsewhere.
Background traffic (``background_traffic:``) is
:class:`~mapfocus.sim.radio.BackgroundTraffic`, transmitted each step after
the team's messages and delivered with them.

The layout (where items and robots start) is the model layer's pure,
seeded placement (:func:`mapfocus.model.layout.plan`), so ``mapfocus
validate`` can tell a team that does not fit without building a world.

Determinism: one seeded generator per purpose (layout, radio, and per robot
GPS and range noise, keyed by the robot's rank in id order; the scenario's
``faults:`` their own, :data:`~mapfocus.sim.faults.FAULT_STREAM`, so a
faulted run draws nothing the fault-free run would; background traffic and
dynamic items theirs too, made only when enabled); every loop runs
in id order; the trace's digest is over exact float reprs
(:mod:`mapfocus.sim.trace`).

Faults (:mod:`mapfocus.sim.faults`): after every step the world starts and
ends the faults due; a stopped robot gets zero velocity every step, its
radio neither sends nor receives, its item drops where it is (unless
``keep_grip``), and the team runs no decision or tick for it (``fault_hooks``);
silenced radios, blind sensors and link faults act where those devices do.

Two engines, the same world bit for bit (``engine=``, :data:`ENGINES`):
``"reference"`` is the plain per-body code (:class:`~mapfocus.sim.physics.Physics`,
:func:`cast_rays`, :func:`~mapfocus.sim.sensors.camera_frame`): slow (cffi
calls per body and property, every camera frame reading every body, rays
against every robot), kept as the reference the fast engine is tested
against (tests/test_fast_world.py). ``"fast"``, the default, reads
every body once per step in a batch (:class:`~mapfocus.sim.physics.FastPhysics`),
finds the bodies a camera, a gripper or a ray may reach on a uniform grid
and applies the reference's exact test to those only
(:func:`cast_rays_fast`, :func:`~mapfocus.sim.sensors.camera_frame_fast`),
and hands the radio its range culling (:class:`~mapfocus.sim.radio.FastRadio`):
the same states, events, frames and scans, in the same order.

>>> from mapfocus.lang.scenario import RobotType, Scenario, TeamSpec, ItemsSpec
>>> sc = Scenario("demo", robot_types={"bot": RobotType("bot")},
...               team=TeamSpec(size=2), items=ItemsSpec(count=3), seed=7)
>>> world = SimWorld(sc)
>>> [r.robot_id for r in world.robots], sorted(world.item_states())
(['r0', 'r1'], ['i0', 'i1', 'i2'])
>>> world.robot("r0").drive(0.3, 0.0)
>>> for _ in range(10):
...     world.step()
>>> round(world.now, 2), world.complete
(0.5, False)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mapfocus.lang.scenario import RobotEntry, RobotType, Scenario
from mapfocus.model.layout import LayoutError, home_box, plan
from mapfocus.model.messages import Message
from mapfocus.model.modeler import SensorProcessor
from mapfocus.model.perception import teammate_attributes
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Point
from mapfocus.model.world import Delivery
from mapfocus.sim.faults import FaultSchedule
from mapfocus.sim.physics import FastPhysics, Physics
from mapfocus.sim.radio import BackgroundTraffic, FastRadio, Radio
from mapfocus.sim.sensors import sensors_for
from mapfocus.sim.support import SupportLedger, carry_rule_kinds

__all__ = ["ENGINES", "Delivery", "LayoutError", "SimRobot", "SimWorld", "cast_rays",
           "cast_rays_fast"]

#: Generator streams of a scenario's seed, besides the layout's (``LAYOUT_STREAM``, 0)
#: and the faults' (4).
_RADIO, _GPS, _RANGE, _BACKGROUND, _DYNAMIC = 1, 2, 3, 5, 6
#: Draws of a free place for a relocated item before it is left where it is.
_PLACE_TRIES = 100
#: The simulation engines: the same world, computed per body or in batches.
ENGINES: tuple[str, ...] = ("fast", "reference")


class SimWorld:
    """Ground truth of one scenario run; steps physics, task rules and radio."""

    name = "sim-world"

    def __init__(self, scenario: Scenario, *, engine: str = "fast") -> None:
        if engine not in ENGINES:
            raise ValueError(f"unknown engine {engine!r}: the choices are "
                             + ", ".join(repr(e) for e in ENGINES))
        #: ``"fast"`` or ``"reference"`` (see the module docstring).
        self.engine = engine
        sc = self.scenario = scenario
        self.dt = self.period = sc.dt
        w, h = sc.arena.width, sc.arena.height
        self.home_box = home_box(sc.arena)
        rng = np.random.default_rng([sc.seed, _RADIO])
        if engine == "fast":
            self.physics: Physics = FastPhysics(width=w, height=h, dt=sc.dt,
                                                wall_thickness=sc.arena.wall_thickness,
                                                cell=_grid_cell(sc))
            self.radio: Radio = FastRadio(sc.radio, dt=sc.dt, rng=rng)
        else:
            self.physics = Physics(width=w, height=h, dt=sc.dt,
                                   wall_thickness=sc.arena.wall_thickness)
            self.radio = Radio(sc.radio, dt=sc.dt, rng=rng)
        task = sc.task
        self.ledger = SupportLedger(**carry_rule_kinds(task))
        self.delivered: list[Delivery] = []
        self.violations = 0
        self._tick = 0
        self._events: list[str] = []
        self._scan: tuple[int, dict[str, tuple[list[float], list[float]]]] = (-1, {})
        self._rays: _RayPlan | None = None  # the fast rays' fixed part (cast_rays_fast)
        entries = sc.robots()
        layout = plan(sc)
        items, starts = layout.items, layout.starts
        self._holder: dict[str, str] = {}  # held item -> holder
        self.failed: set[str] = set()  # robots broken down (see fail())
        #: The scenario's ``faults:`` as they play out (None: it declares none).
        self.faults: FaultSchedule | None = None
        if sc.faults:
            self.faults = FaultSchedule(sc.faults, [e.id for e in entries], dt=sc.dt,
                                        seed=sc.seed)
            if self.faults.has_links:
                self.radio.links = self.faults.link
        for item, p in items.items():
            self.physics.add_item(item, p, radius=sc.items.radius, mass=sc.items.mass)
        self._robots: dict[str, SimRobot] = {}
        for rank, entry in enumerate(entries):
            kind = sc.robot_types[entry.type]
            pos, heading = starts[entry.id]
            self.physics.add_robot(entry.id, pos, radius=kind.radius, mass=kind.mass)
            self._robots[entry.id] = SimRobot(self, entry, kind, heading, rank)
        # What others observe of each robot (its type and capabilities): fixed
        # by the roster, so made once, not again for every sighting.
        self.teammates: dict[str, dict[str, object]] = {
            rid: teammate_attributes(r.kind.name, r.kind.capabilities)
            for rid, r in self._robots.items()}
        if self.faults is not None:
            self._apply_faults([])  # faults at 0 s
        #: Broadcasts from outside the team (None: the scenario declares none).
        self.background: BackgroundTraffic | None = None
        if sc.background.enabled:
            self.background = BackgroundTraffic(
                sc.background, dt=sc.dt, width=w, height=h,
                rng=np.random.default_rng([sc.seed, _BACKGROUND]))
        self._dynamic = (np.random.default_rng([sc.seed, _DYNAMIC])
                         if sc.dynamic_items.enabled else None)
        self.vanished: list[str] = []  # items taken away, in order
        self.relocated = 0             # relocations made

    # -- queries -------------------------------------------------------------------
    @property
    def now(self) -> float:
        """Simulated time: ``tick * dt`` (multiplied, so it never drifts)."""
        return self._tick * self.dt

    @property
    def tick(self) -> int:
        return self._tick

    @property
    def robots(self) -> tuple[SimRobot, ...]:
        """Every robot's adapter, by id."""
        return tuple(self._robots.values())

    def robot(self, robot_id: str) -> SimRobot:
        return self._robots[robot_id]

    @property
    def complete(self) -> bool:
        """True when every item has been brought home (or, with dynamic
        items, taken away)."""
        return not self.physics.item_ids()

    def true_position(self, robot_id: str) -> tuple[float, float]:
        return self.physics.robot_position(robot_id)

    def item_states(self) -> dict[str, tuple[float, float, str | None]]:
        """Every item still in the arena: ``(x, y, holder)``, by id."""
        return {i: (*self.physics.item_position(i), self._holder.get(i))
                for i in self.physics.item_ids()}

    def holder(self, item_id: str) -> str | None:
        """The robot holding ``item_id``, if one does."""
        return self._holder.get(item_id)

    def robot_states(self) -> dict[str, tuple[float, float, float, str | None]]:
        """Every robot: ``(x, y, heading, held item)``, by id."""
        return {rid: (*self.physics.robot_position(rid), r.heading, r.held)
                for rid, r in self._robots.items()}

    def in_home(self, x: float, y: float) -> bool:
        x0, y0, x1, y1 = self.home_box
        return x0 <= x <= x1 and y0 <= y <= y1

    def supporters(self, holder: str) -> list[str]:
        """Mates with a standing declaration of support for ``holder``'s item
        and within the support radius of it, by id (:meth:`supported` counts
        them against the carry rule)."""
        item = self._robots[holder].held
        if item is None:
            return []
        ix, iy = self.physics.item_position(item)
        radius = self.scenario.task.support_radius
        return [s for s in self.ledger.declared(item, holder)
                if math.dist(self.physics.robot_position(s), (ix, iy)) <= radius]

    def supported(self, holder: str) -> bool:
        """Whether ``holder``'s item has the supporters the carry rule needs."""
        return len(self.supporters(holder)) >= self.scenario.task.supporters

    def range_scan(self, robot_id: str) -> tuple[list[float], list[float]]:
        """This step's ray distances and angles for ``robot_id`` (all robots'
        rays are cast together, once per step)."""
        tick, scans = self._scan
        if tick != self._tick:
            scans = cast_rays(self) if self.engine == "reference" else cast_rays_fast(self)
            self._scan = (self._tick, scans)
        distances, angles = scans[robot_id]
        noise = self._robots[robot_id].kind.range.noise
        if noise > 0:
            rng = self._robots[robot_id].range_rng
            distances = [d if math.isinf(d) else max(0.0, d + float(rng.normal(0.0, noise)))
                         for d in distances]
        return distances, angles

    def fail(self, robot_id: str) -> None:
        """Break ``robot_id`` down for good: it stops, its radio goes silent
        (sends nothing, receives nothing), its gripper holds what it holds. For
        testing how the team copes with a mate that disappears."""
        self.failed.add(robot_id)
        self._events.append(f"fail {robot_id}")

    @property
    def fault_hooks(self) -> FaultSchedule | None:
        """What the team reads of the faults (:class:`~mapfocus.robot.team.FaultHooks`):
        the robots stopped now, and where it reports what each robot runs."""
        return self.faults

    def _apply_faults(self, delivered: list[str]) -> None:
        """Start and end the faults due now; a robot newly stopped drops its item."""
        assert self.faults is not None
        before = self.faults.halted
        # Only a trigger reads who holds what: no per-step dict of every robot otherwise.
        holding = ({rid: r.held for rid, r in self._robots.items()}
                   if self.faults.has_triggers else {})
        self._events += self.faults.update(self._tick, holding, delivered)
        for rid in sorted(self.faults.halted - before):
            robot = self._robots[rid]
            if robot.held is not None and not self.faults.keeps_grip(rid):
                self._drop(robot)
        self.radio.mute = self.faults.mute

    def _drop(self, robot: SimRobot) -> None:
        """The gripper of a stopped robot opens: its item drops where it is."""
        item = robot.held
        assert item is not None
        r = self.scenario.items.radius
        w, h = self.scenario.arena.width, self.scenario.arena.height
        ix, iy = self.physics.item_position(item)
        self.physics.drop(item, (min(max(ix, r), w - r), min(max(iy, r), h - r)))
        self._events.append(f"release {robot.robot_id} {item} (stopped)")
        robot.held = None
        del self._holder[item]

    # -- stepping ------------------------------------------------------------------
    def step(self, t: float | None = None) -> None:
        """Advance one ``dt``: drives (refused for unsupported carriers),
        physics, carried items, radio, GPS fixes. ``t`` (from a runtime) must
        be :attr:`now`."""
        if t is not None and abs(t - self.now) > self.dt / 2:
            raise ValueError(f"the world is at {self.now} s, stepped at {t} s")
        self._tick += 1
        delivered = len(self.delivered)
        for robot in self._robots.values():
            self._drive(robot)
        self.physics.step()
        for robot in self._robots.values():
            if robot.held is not None:
                self.physics.place(robot.held, robot.front())
        positions = {rid: self.physics.robot_position(rid) for rid in self._robots}
        self._events += self.radio.transmit(self._tick, positions, on_send=self.ledger.sent)
        if self.background is not None:
            self._events += self.background.transmit(self._tick, positions, self.radio,
                                                     self.now)
        deaf = self.faults.deaf if self.faults is not None else {}
        for receiver, msg in self.radio.due(self._tick):
            if receiver in self.failed:
                self._events.append(f"lose {msg.key} -> {receiver} (failed)")
                continue
            if deaf and receiver in deaf:
                self.radio.lost += 1
                self._events.append(f"lose {msg.key} -> {receiver} ({deaf[receiver]})")
                continue
            self._robots[receiver].inbox.append(msg)
            self.ledger.delivered(receiver, msg)
            self._events.append(f"deliver {msg.key} -> {receiver}")
        for robot in self._robots.values():
            robot.update_fix(self._tick)
        if self.faults is not None:
            self._apply_faults([d.robot for d in self.delivered[delivered:]])
        if self._dynamic is not None:
            self._move_items(self._dynamic)

    def _move_items(self, rng: np.random.Generator) -> None:
        """Dynamic items: each free item, by id, vanishes or is relocated with
        the declared rates (one uniform draw per free item per step: below
        ``p_vanish`` it vanishes, below ``p`` it is relocated, where ``p =
        1 - exp(-(relocate + vanish) dt)`` is the chance that either clock
        rings within the step)."""
        spec, physics = self.scenario.dynamic_items, self.physics
        free = [i for i in sorted(physics.item_ids())
                if i not in self._holder and not self.in_home(*physics.item_position(i))]
        if not free:
            return
        rate = spec.relocate_rate + spec.vanish_rate
        p = -math.expm1(-rate * self.dt)
        p_vanish = p * spec.vanish_rate / rate
        for item, u in zip(free, rng.random(len(free)).tolist(), strict=True):
            if u < p_vanish:
                physics.remove_item(item)
                self.ledger.drop_item(item)
                self.vanished.append(item)
                self._events.append(f"vanish {item}")
            elif u < p:
                self._relocate(item, rng)

    def _relocate(self, item: str, rng: np.random.Generator) -> None:
        """Move ``item`` to a free place drawn uniformly (see :meth:`_free_place`)."""
        place = self._free_place(item, rng)
        if place is None:  # a crowded arena: the item stays, and the trace says so
            self._events.append(f"relocate {item} (no free place)")
            return
        ox, oy = self.physics.item_position(item)
        # Off the floor and back, as a grasp and a drop are (both engines'
        # physics then read the body afresh: a move between steps is exact).
        self.physics.hold(item)
        self.physics.drop(item, place)
        self.relocated += 1
        self._events.append(f"relocate {item} ({ox!r}, {oy!r}) -> ({place[0]!r}, {place[1]!r})")

    def _free_place(self, item: str, rng: np.random.Generator) -> tuple[float, float] | None:
        """A point drawn uniformly inside the items' margin, outside the home
        area, that touches no robot and no other item; None after
        :data:`_PLACE_TRIES` draws that all did."""
        sc = self.scenario
        r, inset = sc.items.radius, sc.items.margin + sc.items.radius
        w, h = sc.arena.width, sc.arena.height
        x0, y0, x1, y1 = self.home_box
        others = [self.physics.item_position(i) for i in self.physics.item_ids() if i != item]
        bodies = [(self.physics.robot_position(rid), rb.kind.radius + r)
                  for rid, rb in self._robots.items()]
        bodies += [(p, 2 * r) for p in others]
        lo_x, hi_x, lo_y, hi_y = min(inset, w / 2), max(w - inset, w / 2), min(inset, h / 2), \
            max(h - inset, h / 2)
        for _ in range(_PLACE_TRIES):
            x, y = float(rng.uniform(lo_x, hi_x)), float(rng.uniform(lo_y, hi_y))
            if x0 - r <= x <= x1 + r and y0 - r <= y <= y1 + r:
                continue
            if all(math.dist((x, y), c) > gap for c, gap in bodies):
                return (x, y)
        return None

    def take_events(self) -> list[str]:
        """The events since the last call, in the order they happened."""
        events, self._events = self._events, []
        return events

    def _drive(self, robot: SimRobot) -> None:
        halted = self.faults is not None and robot.robot_id in self.faults.halted
        vx, vy = (0.0, 0.0) if halted or robot.robot_id in self.failed else robot.command
        speed = math.hypot(vx, vy)
        if speed > robot.kind.max_speed:  # the speed limit keeps the direction
            vx, vy = vx * robot.kind.max_speed / speed, vy * robot.kind.max_speed / speed
        moving = speed > 0.0
        if moving and robot.held is not None and not self.supported(robot.robot_id):
            if not robot.refused:
                self.violations += 1
                self._events.append(f"refuse move {robot.robot_id} {robot.held} (unsupported)")
            robot.refused, vx, vy, moving = True, 0.0, 0.0, False
        else:
            robot.refused = False
        if moving:
            robot.heading = math.atan2(vy, vx)
        self.physics.set_velocity(robot.robot_id, vx, vy)

    # -- what robots do (called by SimRobot) ---------------------------------------
    def _grip(self, robot: SimRobot) -> bool:
        if robot.held is not None:
            return True
        gripper = robot.kind.gripper
        if gripper is None:
            # No gripper: nothing is caught. A catch action retries every tick;
            # the attempt counts once, as a refused move does, until a step
            # passes without one.
            if robot.grip_refused_at < self._tick - 1:
                self.violations += 1
                self._events.append(f"refuse grip {robot.robot_id} (no gripper)")
            robot.grip_refused_at = self._tick
            return False
        x, y = self.physics.robot_position(robot.robot_id)
        reach = robot.kind.radius + gripper.reach
        physics = self.physics
        # The fast engine tests the items its grid puts near, the reference
        # every item: the same test on a superset of the same candidates.
        candidates = (physics.near(x, y, reach)[0] if isinstance(physics, FastPhysics)
                      else physics.item_ids())
        near = sorted((math.dist((x, y), physics.item_position(i)), i)
                      for i in candidates if i not in self._holder)
        near = [c for c in near if c[0] <= reach]
        if not near:
            return False
        item = near[0][1]  # nearest, then smallest id
        robot.held, self._holder[item] = item, robot.robot_id
        self.physics.hold(item)
        self.physics.place(item, robot.front())
        self._events.append(f"grip {robot.robot_id} {item}")
        return True

    def _release(self, robot: SimRobot) -> None:
        item = robot.held
        if item is None:
            return
        ix, iy = self.physics.item_position(item)
        if self.in_home(ix, iy):
            if not self.supported(robot.robot_id):
                self.violations += 1
                self._events.append(f"refuse delivery {robot.robot_id} {item} (unsupported)")
                return
            self.physics.remove_item(item)
            self.ledger.drop_item(item)
            delivery = Delivery(item, robot.robot_id, self.now)
            self.delivered.append(delivery)
            self._events.append(f"release {robot.robot_id} {item}")
            self._events.append(delivery.event)
        else:
            r = self.scenario.items.radius
            w, h = self.scenario.arena.width, self.scenario.arena.height
            self.physics.drop(item, (min(max(ix, r), w - r), min(max(iy, r), h - r)))
            self._events.append(f"release {robot.robot_id} {item}")
        robot.held = None
        del self._holder[item]

    # -- the trace -----------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        """Ground truth now, as plain data (what a trace step records)."""
        if self.engine == "fast":  # the same rows, without the dicts of tuples between
            ph, holder = self.physics, self._holder
            robots = [[rid, *ph.robot_position(rid), r.heading, r.held]
                      for rid, r in self._robots.items()]
            assert isinstance(ph, FastPhysics), "the fast engine has the fast physics"
            items = [[i, x, y, holder.get(i)] for i, x, y in ph.item_rows()]
        else:
            robots = [[rid, x, y, h, held] for rid, (x, y, h, held) in self.robot_states().items()]
            items = [[i, x, y, holder] for i, (x, y, holder) in self.item_states().items()]
        return {"tick": self._tick, "t": self.now, "robots": robots, "items": items,
                "delivered": len(self.delivered)}


class SimRobot:
    """One robot of a :class:`SimWorld`: its :class:`~mapfocus.robot.adapter.RobotAdapter`."""

    def __init__(self, world: SimWorld, entry: RobotEntry, kind: RobotType, heading: float,
                 rank: int) -> None:
        self.robot_id, self.kind, self.world = entry.id, kind, world
        self.heading = heading
        self.command = (0.0, 0.0)
        self.held: str | None = None
        self.refused = False
        self.grip_refused_at = -2  # the last tick a catch was refused (no gripper)
        self.inbox: list[Message] = []
        self._received = 0
        self._seq = 0
        seed = world.scenario.seed
        self.gps_rng = np.random.default_rng([seed, _GPS, rank])
        self.range_rng = np.random.default_rng([seed, _RANGE, rank])
        self._gps_ticks = max(1, round(kind.gps.period / world.dt))
        self.fix = Point(0.0, 0.0)
        self.update_fix(0)
        self._sensors: tuple[SensorProcessor, ...] = sensors_for(self)

    def blind_to(self, sensor: str) -> bool:
        """Whether a ``blind`` fault in force covers this robot's ``sensor``."""
        faults = self.world.faults
        return faults is not None and sensor in faults.blind.get(self.robot_id, ())

    def update_fix(self, tick: int) -> None:
        """The GPS-like device: a new fix every ``gps.period`` (with its noise)."""
        if tick % self._gps_ticks or self.blind_to("gps"):
            return
        x, y = self.world.true_position(self.robot_id)
        noise = self.kind.gps.noise
        if noise > 0:
            dx, dy = self.gps_rng.normal(0.0, noise, 2)
            x, y = x + float(dx), y + float(dy)
        self.fix = Point(x, y)

    def front(self) -> tuple[float, float]:
        """Where a held item rides: just in front of the robot."""
        x, y = self.world.true_position(self.robot_id)
        sc = self.world.scenario
        r = sc.items.radius
        d = self.kind.radius + r
        fx, fy = x + d * math.cos(self.heading), y + d * math.sin(self.heading)
        # Against a wall the item is squeezed to the robot's side, never through it.
        return (min(max(fx, r), sc.arena.width - r), min(max(fy, r), sc.arena.height - r))

    # -- RobotAdapter ------------------------------------------------------------
    def sensors(self) -> Sequence[SensorProcessor]:
        """Camera, range scanners and radio receiver, in that order."""
        return self._sensors

    def state(self) -> RobotState:
        """Pose from the GPS-like device, held item from the gripper sensor."""
        held = None if self.held is not None and self.blind_to("gripper") else self.held
        return RobotState(self.robot_id, self.fix, heading=self.heading,
                          time=self.world.now, held_item=held)

    def now(self) -> float:
        return self.world.now

    def drive(self, vx: float, vy: float) -> None:
        if not (math.isfinite(vx) and math.isfinite(vy)):
            raise ValueError(f"velocity must be finite, not ({vx!r}, {vy!r})")
        self.command = (float(vx), float(vy))

    def grip(self) -> bool:
        return self.world._grip(self)

    def release(self) -> None:
        self.world._release(self)

    def send(self, message: Message) -> None:
        if message.sender != self.robot_id:
            raise ValueError(f"{self.robot_id} cannot send as {message.sender!r}")
        if self.robot_id in self.world.failed:
            return
        self._seq += 1
        fields = message.fields
        if self.world.scenario.radio.beacon and "position" not in fields:
            fields = {**fields, "position": (self.fix.x, self.fix.y)}
        if message.seq == 0 or fields is not message.fields:  # the device numbers messages
            message = Message(message.kind, message.sender, message.addressee, fields,
                              message.sent_at, message.seq or self._seq)
        self.world.radio.submit(message)

    def receive(self) -> list[Message]:
        """Messages delivered since the last call, in delivery order."""
        new = self.inbox[self._received:]
        self._received = len(self.inbox)
        return new


def _grid_cell(sc: Scenario) -> float:
    """The fast engine's grid cell (m): the longest camera or gripper reach of the team."""
    reaches = [1.0]
    for entry in sc.robots():
        kind = sc.robot_types[entry.type]
        if kind.camera is not None:
            reaches.append(kind.camera.range)
        if kind.gripper is not None:
            reaches.append(kind.radius + kind.gripper.reach)
    return max(reaches)


# -- range scanners, all robots at once -------------------------------------------------
def cast_rays(world: SimWorld) -> dict[str, tuple[list[float], list[float]]]:
    """Every robot's rays against every other robot's disc, in numpy (the
    reference: (robots, rays, robots, 2) arrays, quadratic in the team)."""
    robots = world.robots
    centres = np.array([world.true_position(r.robot_id) for r in robots], dtype=float)
    radii = np.array([r.kind.radius for r in robots], dtype=float)
    out: dict[str, tuple[list[float], list[float]]] = {}
    for count in sorted({r.kind.range.count for r in robots}):
        rows = [k for k, r in enumerate(robots) if r.kind.range.count == count]
        idx = np.array(rows)
        heading = np.array([robots[k].heading for k in rows])
        angles = heading[:, None] + 2 * math.pi * np.arange(count)[None, :] / count  # (n, K)
        d = np.stack([np.cos(angles), np.sin(angles)], axis=-1)                    # (n, K, 2)
        origin = centres[idx][:, None, :] + radii[idx][:, None, None] * d          # (n, K, 2)
        oc = centres[None, None, :, :] - origin[:, :, None, :]                     # (n, K, N, 2)
        b = np.einsum("nkd,nkjd->nkj", d, oc)
        disc = b * b - (np.einsum("nkjd,nkjd->nkj", oc, oc) - radii[None, None, :] ** 2)
        root = np.sqrt(np.where(disc >= 0, disc, np.nan))
        t = np.where(b - root >= 0, b - root, b + root)                             # (n, K, N)
        t = np.where((disc >= 0) & (t >= 0), t, np.inf)
        t[np.arange(len(rows)), :, idx] = np.inf                                  # not myself
        ranges = np.array([robots[k].kind.range.range for k in rows])
        best = t.min(axis=2)
        best = np.where(best <= ranges[:, None], best, np.inf)
        for row, k in enumerate(rows):
            out[robots[k].robot_id] = (best[row].tolist(), angles[row].tolist())
    return out



def cast_rays_fast(world: SimWorld, *, all_pairs: int | None = None
                   ) -> dict[str, tuple[list[float], list[float]]]:
    """:func:`cast_rays`, bit for bit, against the discs a ray may reach only.

    Up to ``all_pairs`` robots (:data:`_ALL_PAIRS` by default) the rays go
    through :func:`_cast_rays_few` (the same culling, the formula in plain
    Python floats on the few close pairs: a small team's numpy calls cost
    more than its arithmetic). Above, the culled cast in numpy:

    A ray of robot ``i`` (from its rim, at most ``range`` long) can only hit
    a disc ``j`` whose centre is within ``r_i + range_i + r_j`` of ``i``'s:
    the pairs come from a uniform grid of that cell (numpy, the 3 x 3 cells
    around each robot), so the arrays are (pairs, rays) instead of (robots,
    rays, robots). The rays' directions and origins are computed as the
    reference computes them (the same arrays, the same numpy calls, so
    ``cos``/``sin`` take the same paths); each (ray, disc) pair gets the
    reference's formula term by term (``einsum`` over two terms is the plain
    sum of products, checked by the test); the nearest hit is a minimum,
    which does not depend on the order (but for a tie of ``0.0`` with
    ``-0.0``, a hit at distance zero with ``b`` exactly ``-0.0``: never met,
    and it would show as the sign of a zero only). A disc the grid leaves
    out is farther than the ray reaches, so it would not have changed the
    answer.
    """
    robots = world.robots
    physics = world.physics
    assert isinstance(physics, FastPhysics), "the fast rays need the fast physics"
    ids, centres = physics.robot_slots()
    plan = _ray_plan(world, ids)
    if len(robots) <= (_ALL_PAIRS if all_pairs is None else all_pairs):
        return _cast_rays_few(world, plan, centres)
    out: dict[str, tuple[list[float], list[float]]] = {}
    n, radii = len(robots), plan.radii
    pi, pj = _pairs(centres, plan.cell)
    for count, rows, idx, ranges in plan.groups:
        heading = np.array([robots[k].heading for k in rows])
        angles = heading[:, None] + 2 * math.pi * np.arange(count)[None, :] / count  # (n, K)
        d = np.stack([np.cos(angles), np.sin(angles)], axis=-1)                    # (n, K, 2)
        origin = centres[idx][:, None, :] + radii[idx][:, None, None] * d          # (n, K, 2)
        group = np.full(n, -1, dtype=np.intp)
        group[idx] = np.arange(len(rows))
        mine = group[pi] >= 0
        gi, gj = group[pi[mine]], pj[mine]
        oc = centres[gj][:, None, :] - origin[gi]                                   # (P, K, 2)
        dg = d[gi]
        b = dg[..., 0] * oc[..., 0] + dg[..., 1] * oc[..., 1]
        cc = oc[..., 0] * oc[..., 0] + oc[..., 1] * oc[..., 1]
        disc = b * b - (cc - (radii[gj] ** 2)[:, None])
        root = np.sqrt(np.where(disc >= 0, disc, np.nan))
        t = np.where(b - root >= 0, b - root, b + root)                             # (P, K)
        t = np.where((disc >= 0) & (t >= 0), t, np.inf)
        best = np.full((len(rows), count), np.inf)
        np.minimum.at(best, gi, t)
        best = np.where(best <= ranges[:, None], best, np.inf)
        best_rows, angle_rows = best.tolist(), angles.tolist()
        for row, k in enumerate(rows):
            out[robots[k].robot_id] = (best_rows[row], angle_rows[row])
    return out


def _cast_rays_few(world: SimWorld, plan: _RayPlan, centres: np.ndarray
                   ) -> dict[str, tuple[list[float], list[float]]]:
    """:func:`cast_rays`, bit for bit, for a small team: numpy for the
    directions, plain Python floats for the few (ray, disc) pairs that may hit.

    The reference spends its time in some 25 numpy calls on (robots, rays,
    robots) arrays of a few thousand doubles, nearly all of them rays that
    reach no disc. Here the rays' angles, ``cos`` and ``sin`` are the
    reference's own arrays (the same expressions on the same (n, K) arrays,
    so numpy takes the same paths: the directions are the same doubles);
    one (n, n) distance test keeps the pairs ``(i, j)`` whose centres are
    within the longest ray's reach of a disc (:attr:`_RayPlan.cell`: a disc
    farther away cannot be hit, so leaving it out changes no minimum), and
    each of those pairs gets the reference's formula term by term, in the
    reference's order of operations on IEEE doubles (Python's float
    arithmetic and ``math.sqrt`` round as numpy's elementwise operations
    do; ``radii ** 2`` is numpy's square, ``r * r``): the origin
    ``c + r * d``, ``b = dx * ocx + dy * ocy`` (what ``einsum`` gives for
    two terms, as for the culled numpy cast), the discriminant, the nearer
    root ahead of the origin, the minimum over the discs, the range cut.
    The same caveat as the culled cast: a tie of ``0.0`` with ``-0.0``
    (never met) could show as the sign of a zero.
    """
    robots = world.robots
    radii = plan.radii.tolist()
    xy = centres.tolist()
    diff = centres[:, None, :] - centres[None, :, :]
    close = np.einsum("ijd,ijd->ij", diff, diff) <= plan.cell * plan.cell
    np.fill_diagonal(close, False)  # not myself
    near: list[list[int]] = [[] for _ in robots]
    for i, j in zip(*close.nonzero(), strict=True):
        near[int(i)].append(int(j))
    sqrt, inf = math.sqrt, math.inf
    out: dict[str, tuple[list[float], list[float]]] = {}
    for (count, rows, _idx, ranges), turns in zip(plan.groups, plan.turns, strict=True):
        heading = np.array([robots[k].heading for k in rows])
        angles = heading[:, None] + turns  # (n, K): the reference's sum, its turns made once
        angle_rows = angles.tolist()
        cos_rows: list[list[float]] = []
        sin_rows: list[list[float]] = []
        if any(near[k] for k in rows):  # the directions only when some disc is close
            cos_rows, sin_rows = np.cos(angles).tolist(), np.sin(angles).tolist()
        reach = ranges.tolist()
        for row, k in enumerate(rows):
            others = near[k]
            if not others:
                out[robots[k].robot_id] = ([inf] * count, angle_rows[row])
                continue
            best = [inf] * count
            cx, cy = xy[k]
            ri, cosk, sink = radii[k], cos_rows[row], sin_rows[row]
            h, step = angle_rows[row][0], 2 * math.pi / count
            for j in others:
                jx, jy = xy[j]
                rj = radii[j]
                for ray in _rays_toward(jx - cx, jy - cy, ri, rj, h, step, count):
                    dx, dy = cosk[ray], sink[ray]
                    ox, oy = cx + ri * dx, cy + ri * dy
                    ocx, ocy = jx - ox, jy - oy
                    b = dx * ocx + dy * ocy
                    disc = b * b - ((ocx * ocx + ocy * ocy) - rj * rj)
                    if not disc >= 0:
                        continue
                    root = sqrt(disc)
                    t = b - root
                    if not t >= 0:
                        t = b + root
                        if not t >= 0:
                            continue
                    if t < best[ray]:
                        best[ray] = t
            cut = reach[row]
            best = [d if d <= cut else inf for d in best]
            out[robots[k].robot_id] = (best, angle_rows[row])
    return out


#: The slack (m, rad) of :func:`_rays_toward`'s test: far above the rounding of
#: the ray formula on metre-sized doubles (about 1e-15 m), so a ray it leaves out
#: misses by more than rounding could make up.
_SLACK = 1e-6


def _rays_toward(ux: float, uy: float, ri: float, rj: float, heading: float, step: float,
                 count: int) -> range | list[int]:
    """The rays (``heading + k * step``, ``k < count``) of a disc of radius
    ``ri`` that may hit a disc of radius ``rj`` at offset ``(ux, uy)``: a
    superset, in increasing ``k``, of those the ray formula finds a hit for.

    A ray starts on the rim of its disc along a line through the centre, so
    it meets the other disc only if that line passes within ``rj`` of the
    other centre (angle ``phi``, distance ``D``), i.e. within ``asin(rj / D)``
    of ``phi``; and, when the discs are apart (``D > ri + rj``), only ahead
    (behind, the origin is outside the disc and both roots are negative).
    Discs that touch or overlap get every ray. Everything is widened by
    :data:`_SLACK`, so a ray left out misses by far more than the rounding.

    >>> list(_rays_toward(1.0, 0.0, 0.1, 0.1, 0.0, math.pi / 2, 4))  # ahead only
    [0]
    >>> _rays_toward(0.15, 0.0, 0.1, 0.1, 0.0, math.pi / 2, 4)  # overlapping: all
    range(0, 4)
    """
    dist = math.hypot(ux, uy)
    if dist <= ri + rj + _SLACK or not abs(heading) <= 1e3:
        # Touching discs; or a heading so far from [-pi, pi] (never: headings
        # come from atan2) that the angle arithmetic below would round coarsely.
        return range(count)
    half = math.asin(min(1.0, (rj + _SLACK) / dist)) + _SLACK
    rel = (math.atan2(uy, ux) - heading) / step
    width = half / step + _SLACK
    lo, hi = math.ceil(rel - width), math.floor(rel + width)
    if hi - lo + 1 >= count:
        return range(count)
    if lo >= 0 and hi < count:  # no wrap past ray 0: the rays as they are
        return range(lo, hi + 1)
    return sorted({k % count for k in range(lo, hi + 1)})


@dataclass(frozen=True)
class _RayPlan:
    """What the fast rays need of the team that does not change: made once."""

    ids: tuple[str, ...]
    radii: np.ndarray
    #: The pairs' grid cell: the longest reach of a ray to a disc's centre, and a hair.
    cell: float
    #: Per ray count: (count, robot ranks, the same as an array, their ranges).
    groups: tuple[tuple[int, list[int], np.ndarray, np.ndarray], ...]
    #: Per group, the rays' turns from the heading: the reference's
    #: ``2 * math.pi * np.arange(count)[None, :] / count``, made once.
    turns: tuple[np.ndarray, ...] = ()


def _ray_plan(world: SimWorld, ids: list[str]) -> _RayPlan:
    """The team's :class:`_RayPlan`, made at the first cast and kept on the world."""
    plan: _RayPlan | None = getattr(world, "_rays", None)
    if plan is not None and list(plan.ids) == ids:
        return plan
    robots = world.robots
    assert ids == [r.robot_id for r in robots], "robots are added to the physics in id order"
    radii = np.array([r.kind.radius for r in robots], dtype=float)
    reach = max(r.kind.radius + r.kind.range.range for r in robots) + float(radii.max())
    groups = []
    for count in sorted({r.kind.range.count for r in robots}):
        rows = [k for k, r in enumerate(robots) if r.kind.range.count == count]
        groups.append((count, rows, np.array(rows),
                       np.array([robots[k].kind.range.range for k in rows])))
    turns = tuple(2 * math.pi * np.arange(count)[None, :] / count for count, *_ in groups)
    plan = _RayPlan(tuple(ids), radii, reach * (1 + 1e-9) + 1e-9, tuple(groups), turns)
    world._rays = plan
    return plan


#: Up to this many robots :func:`cast_rays_fast` takes :func:`_cast_rays_few` (measured
#: on the scaled foraging scene: 4 robots 32 us a step against the reference's 92, 10
#: robots 74 against 151; the culled numpy cast costs less from about 48 robots on).
_ALL_PAIRS = 40


def _pairs(centres: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Every ordered pair ``(i, j)``, ``i != j``, of the points in the same or
    neighbouring cells of side ``cell``: all pairs closer than ``cell`` (and
    some farther), in numpy.

    >>> pi, pj = _pairs(np.array([[0.0, 0.0], [0.5, 0.0], [5.0, 5.0]]), 1.0)
    >>> sorted(zip(pi.tolist(), pj.tolist()))
    [(0, 1), (1, 0)]
    """
    n = len(centres)
    cells = np.floor(centres / cell).astype(np.int64)
    stride = 1 << 20
    keys = cells[:, 0] * stride + cells[:, 1]
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    # The 9 neighbouring cells' keys of every point, found at once.
    around = np.array([di * stride + dj for di in (-1, 0, 1) for dj in (-1, 0, 1)],
                      dtype=np.int64)
    want = (around[:, None] + keys[None, :]).ravel()
    lo = np.searchsorted(sorted_keys, want, side="left")
    counts = np.searchsorted(sorted_keys, want, side="right") - lo
    total = int(counts.sum())
    first = np.repeat(np.tile(np.arange(n), len(around)), counts)
    offset = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    second = order[np.repeat(lo, counts) + offset]
    other = first != second
    return first[other], second[other]
