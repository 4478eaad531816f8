"""The scripted kinematic backend: a world of points, and the robots' adapters.

No physics: robots are points that move at their commanded velocity (capped
at each robot's ``max_speed``), items are points, the home area is a disc or
a square in a corner of a rectangular arena whose walls clamp positions.
:class:`ScriptedWorld` advances everything by a fixed ``dt`` per
:meth:`~ScriptedWorld.step`, in robot-id order; its radio delivers messages
``latency_ticks`` steps after they were sent, and may lose, delay (jitter),
reorder or duplicate them, all drawn from one seeded generator. The same
configuration and seed give the same :meth:`~ScriptedWorld.trace_sha256`.
:class:`ScriptedWorld` is a :class:`~mapfocus.model.world.World` whose robots
are :class:`~mapfocus.robot.adapter.RobotAdapter` s, so a
:class:`~mapfocus.robot.team.Team` runs on it as on the pymunk simulator.

>>> world = ScriptedWorld(arena=(10, 10), home=HomeArea.corner(1.5),
...                       items={"i-1": (3.0, 1.0)},
...                       robots=[RobotSpec("r1", (1.0, 1.0), max_speed=0.5)], dt=0.1)
>>> r1 = world.robot("r1")
>>> r1.drive(10.0, 0.0)                     # asks for 10 m/s, gets 0.5 m/s
>>> for _ in range(40):
...     world.step()
>>> r1.state().pose, r1.grip(), r1.state().held_item
(Point(3, 1, 0), True, 'i-1')
>>> r1.drive(-0.5, 0.0)
>>> for _ in range(45):
...     world.step()
>>> r1.release(); world.delivered
[Delivery(item='i-1', robot='r1', time=8.5)]

Each :class:`ScriptedRobot` implements :class:`~mapfocus.robot.adapter.RobotAdapter`,
and is the template for a real robot's adapter. What a real adapter must
provide, method by method:

* ``robot_id`` -- the robot's id, unique in the team and distinct from every
  object id (world-model objects share one namespace).
* ``sensors()`` -- the :class:`~mapfocus.model.modeler.SensorProcessor` s the
  runtime runs, each with ``name``, ``period`` (s between acquisitions) and
  ``latency`` (s the interpretation takes; the threaded runtime measures
  it instead). ``read(t)`` must only *acquire* (grab the frame, copy the
  scan, drain the radio queue) and return quickly, None when there is
  nothing; ``interpret(reading, snapshot, t)`` turns the reading into
  Upsert/Delete ops, may consult the snapshot, and must not touch the
  device. Here: a camera (:class:`~mapfocus.model.perception.Camera`: items,
  home, robots within range and field of view, source ``sensor:camera``),
  range scanners (:class:`~mapfocus.model.perception.RangeScanners`: robots
  within 1 m, ``sensor:range``) and the radio (:class:`RadioSensor`: every
  received message, once, as a ``communication`` object by
  :func:`~mapfocus.model.messages.as_world_object`). The camera and range
  scanners are the model layer's, which interprets their readings for every
  world alike; this backend gives them its acquisition (``look``). A real
  camera needs a recogniser where this one reads ground truth.
* ``state()`` -- a fresh :class:`~mapfocus.model.robotstate.RobotState`: pose from
  the GPS-like device, heading, the robot's clock, and the held item from
  the gripper sensor. It must not block (the focuser calls it every pass).
* ``now()`` -- the robot's clock, the same one ``state().time`` and message
  ``sent_at`` use (here simulated: ``tick * dt``; on a robot, monotonic s).
* ``drive(vx, vy)`` -- a non-blocking velocity set-point in the room frame,
  kept until the next command; the adapter enforces the robot's speed limit
  and stops at walls (a real one also has a watchdog that stops the robot
  when commands stop coming).
* ``grip()`` -- close the gripper; True if something is held afterwards
  (the gripper sensor). Here it catches the nearest free item within
  ``reach`` (distance, then id).
* ``release()`` -- open the gripper. Here an item released inside the home
  area is delivered and leaves the world.
* ``send(message)`` -- hand the message to the radio, non-blocking. The
  device numbers unnumbered messages (``seq`` 0) so that ``Message.key``
  is unique per sender, and refuses messages in another robot's name.
  Delivery is best effort: loss, delay and reordering are expected and the
  protocol (``behaviours/recruit.yaml``, :mod:`mapfocus.robot.protocols`) copes with them.
* ``receive()`` (not part of the protocol, but every adapter has it) -- the
  messages received since the last call, once each, for controllers that
  run the handshake directly; independent of the radio sensor's own cursor.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from mapfocus.model.messages import Message, as_world_object
from mapfocus.model.modeler import Op, SensorProcessor, Upsert
from mapfocus.model.perception import (
    HOME_ID,
    Camera,
    CameraSpec,
    Frame,
    RangeScanners,
    Sighting,
    teammate_attributes,
)
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Point, distance2d
from mapfocus.model.world import Delivery
from mapfocus.model.worldmodel import Snapshot
from mapfocus.sim.trace import trace_sha256

# HOME_ID, CameraSpec and Delivery are the model's (mapfocus.model.perception and
# .world), named here too for the code that imported them from this backend.
__all__ = [
    "HOME_ID",
    "CameraSpec",
    "Delivery",
    "HomeArea",
    "RadioModel",
    "RadioSensor",
    "RangeSpec",
    "RobotSpec",
    "ScriptedRobot",
    "ScriptedWorld",
    "StepRecord",
]


# -- configuration ---------------------------------------------------------------------
@dataclass(frozen=True)
class RadioModel:
    """How the radio treats each (message, receiver) delivery.

    ``range`` (m, None: unlimited) is checked at send time; each delivery is
    lost with probability ``loss``, delayed ``latency_ticks`` steps plus a
    uniform ``0..jitter_ticks`` more, duplicated with probability
    ``duplicate`` (the copy arrives one step later), and the deliveries due
    at one step are shuffled when ``reorder`` is set. Only the features in
    use draw random numbers.
    """

    range: float | None = None
    loss: float = 0.0
    reorder: bool = False
    latency_ticks: int = 1
    jitter_ticks: int = 0
    duplicate: float = 0.0

    def __post_init__(self) -> None:
        if self.range is not None and not self.range >= 0:
            raise ValueError(f"radio range must be >= 0 or None, not {self.range!r}")
        for name in ("loss", "duplicate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"radio {name} must be a probability in [0, 1]")
        if self.latency_ticks < 1 or self.jitter_ticks < 0:
            raise ValueError("radio latency_ticks must be >= 1 and jitter_ticks >= 0")


@dataclass(frozen=True)
class HomeArea:
    """The home area: a disc of ``radius``, or an axis-aligned square of
    half-side ``radius``, around ``center``.

    >>> home = HomeArea.corner(2.0, shape="square")
    >>> home.contains(Point(1.9, 0.1)), home.contains(Point(2.1, 1.0))
    (True, False)
    >>> HomeArea.corner(2.0).contains(Point(1.9, 0.1))          # a disc
    False
    """

    center: Point
    radius: float
    shape: Literal["disc", "square"] = "disc"

    @classmethod
    def corner(cls, size: float, shape: Literal["disc", "square"] = "disc", *,
               arena: tuple[float, float] = (10.0, 10.0),
               at: Literal["sw", "se", "nw", "ne"] = "sw") -> HomeArea:
        """The disc or square inscribed in the ``size`` x ``size`` corner ``at``."""
        w, h = arena
        x = size / 2 if at in ("sw", "nw") else w - size / 2
        y = size / 2 if at in ("sw", "se") else h - size / 2
        return cls(Point(x, y), size / 2, shape)

    def contains(self, p: Point) -> bool:
        dx, dy = abs(p.x - self.center.x), abs(p.y - self.center.y)
        if self.shape == "square":
            return dx <= self.radius and dy <= self.radius
        return dx * dx + dy * dy <= self.radius * self.radius


@dataclass(frozen=True)
class RangeSpec:
    """The ring of range scanners: other robots within ``range`` (m)."""

    period: float = 0.02
    latency: float = 0.001
    range: float = 1.0


@dataclass(frozen=True)
class RobotSpec:
    """One robot: id, start position, speed limit (m/s), gripper reach (m),
    and its sensors (``radio_period`` None: every world step). The camera
    (:class:`~mapfocus.model.perception.CameraSpec`) sees all round unless
    given a field of view. ``robot_type`` and ``capabilities`` are what the
    others observe of it (the ``robot`` objects' attributes of those names)."""

    robot_id: str
    position: tuple[float, float]
    max_speed: float = 0.5
    heading: float = 0.0
    reach: float = 0.3
    camera: CameraSpec = field(default_factory=lambda: CameraSpec(fov=None))
    ranger: RangeSpec = field(default_factory=RangeSpec)
    radio_period: float | None = None
    robot_type: str | None = None
    capabilities: tuple[str, ...] = ("camera", "gripper")


@dataclass(frozen=True)
class StepRecord:
    """What one step left behind: every robot ``(id, x, y, heading, held)``,
    every item ``(id, x, y, held_by)``, and the events since the last step
    (sends, losses, deliveries, grips, releases, in the order they happened)."""

    tick: int
    time: float
    robots: tuple[tuple[str, float, float, float, str | None], ...]
    items: tuple[tuple[str, float, float, str | None], ...]
    events: tuple[str, ...]

    def line(self) -> str:
        """A canonical text form (``repr`` of floats is exact and stable)."""
        return repr((self.tick, self.time, self.robots, self.items, self.events))


# -- the world's mutable parts ---------------------------------------------------------
@dataclass
class _Body:
    x: float
    y: float
    heading: float
    max_speed: float
    vx: float = 0.0
    vy: float = 0.0
    held: str | None = None


@dataclass
class _Item:
    x: float
    y: float
    held_by: str | None = None


class _Runtime(Protocol):
    """What :meth:`ScriptedWorld.run_with` needs of a runtime."""

    def run_until(self, t_end: float) -> None: ...


@dataclass(frozen=True)
class _InFlight:
    receiver: str
    message: Message


class ScriptedWorld:
    """Ground truth of the arena; steps the robots, items and radio.

    Two ways to run robots' sensors against it in simulated time:

    * one robot: the world is a :class:`~mapfocus.runtime.PeriodicEntity`
      (``period = dt``); added to the robot's
      :class:`~mapfocus.runtime.simulated.SimulatedRuntime` as its first
      entity, it steps at ``t`` to ``t + dt`` after the sensors acquired at
      ``t`` (a sensor whose acquisitions fall between ticks then sees the
      next tick's world a little early);
    * a team, one runtime (and World Modeler) per robot: :meth:`run_with`
      runs them in lockstep -- each tick, every runtime runs its events of
      ``[now, now + dt)`` against the world as it is at ``now``, in the
      order given, then the world steps.
    """

    name = "scripted-world"

    def __init__(
        self,
        *,
        arena: tuple[float, float] = (10.0, 10.0),
        home: HomeArea | None = None,
        items: Mapping[str, tuple[float, float]] | None = None,
        robots: Sequence[RobotSpec] = (),
        dt: float = 0.05,
        seed: int | np.random.Generator = 0,
        radio: RadioModel | None = None,
    ) -> None:
        if not (arena[0] > 0 and arena[1] > 0 and dt > 0):
            raise ValueError("arena sides and dt must be > 0")
        self.arena = (float(arena[0]), float(arena[1]))
        self.home = home if home is not None else HomeArea.corner(2.0, arena=self.arena)
        self.dt = float(dt)
        self.period = self.dt
        self.radio = radio if radio is not None else RadioModel()
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.delivered: list[Delivery] = []
        self._tick = 0
        start = dict(items or {})
        self._check_ids(robots, start)
        # Dicts keep insertion order; both are built sorted by id, so every loop
        # over them runs in id order.
        self._items = {i: _Item(*self._clamp(*start[i])) for i in sorted(start)}
        specs = sorted(robots, key=lambda s: s.robot_id)
        self._bodies = {s.robot_id: _Body(*self._clamp(*s.position), s.heading, s.max_speed)
                        for s in specs}
        self._robots = {s.robot_id: ScriptedRobot(self, s) for s in specs}
        # What others observe of each robot: fixed by its spec, made once.
        self._teammates = {s.robot_id: teammate_attributes(s.robot_type, s.capabilities)
                           for s in specs}
        self._in_flight: dict[int, list[_InFlight]] = {}
        self._events: list[str] = []
        self._records: list[StepRecord] = []

    # -- queries -------------------------------------------------------------------
    @property
    def now(self) -> float:
        """Simulated time: ``tick * dt`` (multiplied, so it never drifts)."""
        return self._tick * self.dt

    @property
    def tick(self) -> int:
        return self._tick

    @property
    def robots(self) -> tuple[ScriptedRobot, ...]:
        """Every robot's adapter, by id."""
        return tuple(self._robots.values())

    def robot(self, robot_id: str) -> ScriptedRobot:
        return self._robots[robot_id]

    def position(self, robot_id: str) -> Point:
        b = self._bodies[robot_id]
        return Point(b.x, b.y)

    def items(self) -> dict[str, Point]:
        """Positions of the items still in the arena, by id."""
        return {i: Point(it.x, it.y) for i, it in self._items.items()}

    def held_items(self) -> dict[str, str]:
        """``{item: holder}`` for every held item, by item id."""
        return {i: it.held_by for i, it in self._items.items() if it.held_by is not None}

    def robots_near(self, p: Point, radius: float, *, exclude: str | None = None) -> list[str]:
        """Robots within ``radius`` of ``p`` (2D), by id."""
        return [r for r in self._bodies
                if r != exclude and distance2d(self.position(r), p) <= radius]

    def supporters(self, item_id: str, radius: float) -> list[str]:
        """Robots other than the holder within ``radius`` of a held item: what
        the simulator's two-robot carrying rule needs (empty if not held)."""
        it = self._items.get(item_id)
        if it is None or it.held_by is None:
            return []
        return self.robots_near(Point(it.x, it.y), radius, exclude=it.held_by)

    # -- stepping ------------------------------------------------------------------
    def step(self, t: float | None = None) -> None:
        """Advance one ``dt``: move robots (by id), carried items, deliver the
        radio's due messages, record. ``t`` (from a runtime) must be :attr:`now`."""
        if t is not None and abs(t - self.now) > self.dt / 2:
            raise ValueError(f"the world is at {self.now} s, stepped at {t} s")
        self._tick += 1
        for body in self._bodies.values():
            self._move(body)
            if body.held is not None:  # a held item moves with its holder
                carried = self._items[body.held]
                carried.x, carried.y = body.x, body.y
        self._deliver(self._in_flight.pop(self._tick, []))
        self._record()

    def run(self, steps: int) -> None:
        for _ in range(steps):
            self.step()

    def run_with(self, runtimes: Sequence[_Runtime], until: float) -> None:
        """Step in lockstep with ``runtimes`` until :attr:`now` reaches ``until``."""
        while self.now < until - self.dt * 1e-6:
            end = (self._tick + 1) * self.dt
            for rt in runtimes:
                rt.run_until(end)  # the events of [now, end): the world stands still
            self.step()

    def trace(self) -> list[StepRecord]:
        """Every step's record so far (events after the last step are pending)."""
        return list(self._records)

    def trace_sha256(self) -> str:
        """A digest of :meth:`trace` (:func:`~mapfocus.sim.trace.trace_sha256`
        of the records' lines): equal for equal runs, bit for bit."""
        return trace_sha256(rec.line() for rec in self._records)

    # -- what robots do (called by ScriptedRobot) ----------------------------------
    def _move(self, b: _Body) -> None:
        vx, vy = b.vx, b.vy
        speed = math.hypot(vx, vy)
        if speed > b.max_speed:  # the speed limit keeps the direction
            vx, vy = vx * b.max_speed / speed, vy * b.max_speed / speed
        if vx != 0.0 or vy != 0.0:
            b.heading = math.atan2(vy, vx)
        b.x, b.y = self._clamp(b.x + vx * self.dt, b.y + vy * self.dt)

    def _teammate(self, robot_id: str) -> dict[str, object]:
        """What the others observe of ``robot_id``: its type and capabilities."""
        return self._teammates[robot_id]

    def _clamp(self, x: float, y: float) -> tuple[float, float]:
        w, h = self.arena
        return (min(max(float(x), 0.0), w), min(max(float(y), 0.0), h))

    def _grip(self, robot_id: str, reach: float) -> bool:
        body = self._bodies[robot_id]
        if body.held is not None:
            return True
        here = Point(body.x, body.y)
        free = [(distance2d(here, Point(it.x, it.y)), i) for i, it in self._items.items()
                if it.held_by is None]
        near = [c for c in free if c[0] <= reach]
        if not near:
            return False
        _, item = min(near)  # nearest, then smallest id
        body.held, self._items[item].held_by = item, robot_id
        self._items[item].x, self._items[item].y = body.x, body.y
        self._events.append(f"grip {robot_id} {item}")
        return True

    def _release(self, robot_id: str) -> None:
        body = self._bodies[robot_id]
        item = body.held
        if item is None:
            return
        body.held = None
        self._items[item].held_by = None
        self._events.append(f"release {robot_id} {item}")
        if self.home.contains(Point(body.x, body.y)):
            del self._items[item]
            delivery = Delivery(item, robot_id, self.now)
            self.delivered.append(delivery)
            self._events.append(delivery.event)

    def _send(self, msg: Message) -> None:
        to = "*" if msg.broadcast else msg.addressee
        self._events.append(f"send {msg.key} {msg.kind} to {to}")
        if msg.broadcast:
            receivers = [r for r in self._bodies if r != msg.sender]
        elif msg.addressee in self._bodies and msg.addressee != msg.sender:
            receivers = [str(msg.addressee)]
        else:
            self._events.append(f"lose {msg.key} -> {to} (no such robot)")
            return
        for r in receivers:
            self._route(msg, r)

    def _route(self, msg: Message, receiver: str) -> None:
        radio, key = self.radio, msg.key
        if radio.range is not None and distance2d(
                self.position(msg.sender), self.position(receiver)) > radio.range:
            self._events.append(f"lose {key} -> {receiver} (range)")
            return
        if radio.loss > 0 and self.rng.random() < radio.loss:
            self._events.append(f"lose {key} -> {receiver} (loss)")
            return
        due = self._tick + radio.latency_ticks
        if radio.jitter_ticks:
            due += int(self.rng.integers(0, radio.jitter_ticks + 1))
        self._in_flight.setdefault(due, []).append(_InFlight(receiver, msg))
        if radio.duplicate > 0 and self.rng.random() < radio.duplicate:
            self._in_flight.setdefault(due + 1, []).append(_InFlight(receiver, msg))

    def _deliver(self, due: list[_InFlight]) -> None:
        if self.radio.reorder and len(due) > 1:
            due = [due[i] for i in self.rng.permutation(len(due))]
        for f in due:
            self._robots[f.receiver]._inbox.append(f.message)
            self._events.append(f"deliver {f.message.key} -> {f.receiver}")

    def _record(self) -> None:
        robots = tuple((r, b.x, b.y, b.heading, b.held) for r, b in self._bodies.items())
        items = tuple((i, it.x, it.y, it.held_by) for i, it in self._items.items())
        self._records.append(StepRecord(self._tick, self.now, robots, items,
                                        tuple(self._events)))
        self._events = []

    @staticmethod
    def _check_ids(robots: Sequence[RobotSpec], items: Mapping[str, object]) -> None:
        ids = [s.robot_id for s in robots]
        if len(set(ids)) != len(ids):
            raise ValueError("robot ids must be unique")
        clash = (set(ids) & set(items)) | ({HOME_ID} & (set(ids) | set(items)))
        if clash:
            raise ValueError(f"ids used twice in the world model: {sorted(clash)}")


class ScriptedRobot:
    """One robot of a :class:`ScriptedWorld`: its :class:`RobotAdapter`."""

    __slots__ = ("_inbox", "_received", "_sensors", "_seq", "_world", "robot_id", "spec")

    def __init__(self, world: ScriptedWorld, spec: RobotSpec) -> None:
        self.robot_id = spec.robot_id
        self.spec = spec
        self._world = world
        self._inbox: list[Message] = []  # every delivered message, in delivery order
        self._received = 0  # receive()'s cursor into the inbox
        self._seq = 0
        radio_period = world.dt if spec.radio_period is None else spec.radio_period
        ranger = spec.ranger
        self._sensors: tuple[SensorProcessor, ...] = (
            Camera(spec.camera, self._frame),
            RangeScanners(self.robot_id, self._near, period=ranger.period,
                          latency=ranger.latency),
            RadioSensor(self, radio_period))

    @property
    def world(self) -> ScriptedWorld:
        return self._world

    @property
    def max_speed(self) -> float:
        """The speed limit (m/s); settable (e.g. 0 while an item lacks support)."""
        return self._world._bodies[self.robot_id].max_speed

    @max_speed.setter
    def max_speed(self, value: float) -> None:
        self._world._bodies[self.robot_id].max_speed = max(0.0, float(value))

    def sensors(self) -> Sequence[SensorProcessor]:
        """Camera, range scanners and radio, in that order."""
        return self._sensors

    def state(self) -> RobotState:
        b = self._world._bodies[self.robot_id]
        return RobotState(self.robot_id, Point(b.x, b.y), heading=b.heading,
                          time=self._world.now, held_item=b.held)

    def now(self) -> float:
        return self._world.now

    def drive(self, vx: float, vy: float) -> None:
        if not (math.isfinite(vx) and math.isfinite(vy)):
            raise ValueError(f"velocity must be finite, not ({vx!r}, {vy!r})")
        b = self._world._bodies[self.robot_id]
        b.vx, b.vy = float(vx), float(vy)

    def grip(self) -> bool:
        return self._world._grip(self.robot_id, self.spec.reach)

    def release(self) -> None:
        self._world._release(self.robot_id)

    def send(self, message: Message) -> None:
        if message.sender != self.robot_id:
            raise ValueError(f"{self.robot_id} cannot send as {message.sender!r}")
        self._seq += 1
        if message.seq == 0:  # the device numbers unnumbered messages
            message = Message(message.kind, message.sender, message.addressee,
                              message.fields, message.sent_at, self._seq)
        self._world._send(message)

    def receive(self) -> list[Message]:
        """Messages delivered since the last call, in delivery order."""
        new = self._inbox[self._received:]
        self._received = len(self._inbox)
        return new

    # -- what the sensors acquire (the model's sensor processors interpret it) ----
    def _frame(self, t: float) -> Frame:
        """The camera: ideal recognition of items, the home area and the other
        robots in view (ground truth)."""
        world, me, spec = self._world, self.robot_id, self.spec.camera
        s = self.state()
        seen: list[Sighting] = []
        # Copied first: a runtime's sensor thread may read while the world steps.
        for i, it in list(world._items.items()):
            if spec.sees(s.pose, s.heading, Point(it.x, it.y)):
                seen.append(Sighting("item", i, Point(it.x, it.y), {"held_by": it.held_by}))
        for r, b in list(world._bodies.items()):
            if r != me and spec.sees(s.pose, s.heading, Point(b.x, b.y)):
                seen.append(Sighting("robot", r, Point(b.x, b.y),
                                     {"heading": b.heading, "holding": b.held,
                                      **world._teammate(r)}))
        home = world.home
        if home.contains(s.pose) or spec.sees(s.pose, s.heading, home.center,
                                              reach=spec.range + home.radius):
            seen.append(Sighting("home", HOME_ID, home.center, {"radius": home.radius}))
        return Frame(s.pose, s.heading, tuple(seen))

    def _near(self, t: float) -> tuple[Sighting, ...] | None:
        """The range scanners: the other robots within range, recognised."""
        world, me = self._world, self.robot_id
        near = world.robots_near(world.position(me), self.spec.ranger.range, exclude=me)
        return tuple(Sighting("robot", r, world.position(r), world._teammate(r))
                     for r in near) or None


# -- the radio receiver -------------------------------------------------------------
class RadioSensor:
    """The radio as a sensor: messages received since the last reading, each
    once, become ``communication`` objects (Communication@EveryWhere)."""

    name = "radio"
    latency = 0.0

    def __init__(self, robot: ScriptedRobot, period: float) -> None:
        self.robot, self.period = robot, period
        self._cursor = 0

    def read(self, t: float) -> tuple[Message, ...] | None:
        inbox = self.robot._inbox
        new = tuple(inbox[self._cursor:])
        self._cursor = len(inbox)
        return new or None

    def interpret(self, reading: tuple[Message, ...], world: Snapshot, t: float) -> Iterable[Op]:
        return [Upsert(as_world_object(m)) for m in reading]

