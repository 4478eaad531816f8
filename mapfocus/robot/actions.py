"""Action primitives: the leaves that behaviours are built from.

An LLB binds one registered action to parameters (``move_to_nearest`` with
``type: item, speed: 0.4``). Actions are py_trees behaviours written the
py_trees way: configuration in ``__init__``, binding to the robot in
``setup()``, reset in ``initialise()``, a non-blocking ``update()`` that
issues commands through the :class:`~mapfocus.robot.adapter.RobotAdapter` and
returns at once. They read the world only through the robot's focused map.

Every action has a manifest (name, typed parameters, documentation) in an
:class:`~mapfocus.lang.manifests.ActionRegistry`, BehaviorTree.CPP style:
YAML files may only use registered names, checked against the manifests
before anything is built, and :func:`build_action` makes the leaf from the
class the manifest names. The built-in classes take their ``params`` from
their manifests. ``mapfocus primitives`` lists them.

>>> from mapfocus.lang.manifests import DEFAULT_ACTIONS
>>> leaf_class = DEFAULT_ACTIONS.implementation("wander")
>>> leaf_class is Wander, leaf_class.params is DEFAULT_ACTIONS.spec("wander")
(True, True)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import py_trees
from py_trees.common import Status

from mapfocus.bt.lean import LeanBehaviour
from mapfocus.bt.status import FAILURE as _FAILURE
from mapfocus.bt.status import RUNNING as _RUNNING
from mapfocus.bt.status import SUCCESS as _SUCCESS
from mapfocus.focus.metrics import Param
from mapfocus.lang.compute import Work
from mapfocus.lang.exprparams import BoundExpr
from mapfocus.lang.manifests import ActionRegistry, builtin_params
from mapfocus.lang.protocolspec import ProtocolDef
from mapfocus.lang.variables import stored_value
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.messages import Message
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Everywhere, Point, distance2d
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.adapter import RobotAdapter

__all__ = [
    "Action",
    "CatchItem",
    "FollowPartner",
    "GoTo",
    "MoveTo",
    "MoveToHome",
    "MoveToNearest",
    "ReleaseItem",
    "RobotContext",
    "SendMessage",
    "SetVariable",
    "StopMoving",
    "Wait",
    "Wander",
    "build_action",
]


@dataclass(slots=True)
class RobotContext:
    """What a robot's behaviours are bound to: its adapter, focused map,
    random generator and blackboard namespace (``/<robot id>``)."""

    robot_id: str
    adapter: RobotAdapter
    focused_map: FocusedMap
    rng: np.random.Generator
    state_override: Callable[[], RobotState] | None = None
    extras: dict[str, Any] = field(default_factory=dict)  # per-robot state of primitives
    # The robot's declared variables (``variables:``), read as ``var.NAME`` and
    # written by ``set``: a store of its own, never shared with another robot.
    variables: dict[str, Any] = field(default_factory=dict)
    # The option the Selector's game gave this robot on the decision now running
    # (``choose:``), e.g. the id of the call to answer; None without a game.
    choice: str | None = None
    # The protocols the robot's CBs agree by (``protocols:``), by name, and the
    # kinds of its variables: what its protocol sessions are made from.
    protocols: Mapping[str, ProtocolDef] = field(default_factory=dict)
    variable_kinds: Mapping[str, str] = field(default_factory=dict)
    # The tally the robot's tree charges its deliberation to (conditions,
    # objects examined, games) under bounded computation; None: free, nothing
    # is counted (mapfocus.robot.compute).
    work: Work | None = None
    _seq: int = field(default=0, init=False)
    _partner: str | None = field(default=None, init=False)
    # The behaviour the committed decision runs (None: idle); carried by every
    # state so that ``behaviour_in`` and ``me.behaviour`` see it.
    _behaviour: str | None = field(default=None, init=False)
    # One robot state per clock reading: many leaves ask for it in one tick.
    _cached: tuple[float, RobotState] | None = field(default=None, init=False, repr=False)

    @property
    def partner(self) -> str | None:
        """The mate the handshake gave this robot (set by the cooperative primitives)."""
        return self._partner

    @partner.setter
    def partner(self, value: str | None) -> None:
        if value != self._partner:
            self._partner = value
            self._cached = None

    @property
    def behaviour(self) -> str | None:
        """The behaviour the Selector's committed decision runs (set by the brain)."""
        return self._behaviour

    @behaviour.setter
    def behaviour(self, value: str | None) -> None:
        if value != self._behaviour:
            self._behaviour = value
            self._cached = None

    @property
    def namespace(self) -> str:
        return f"/{self.robot_id}"

    def state(self) -> RobotState:
        """The adapter's state, with the partner the handshake gave this robot
        and the behaviour the committed decision runs."""
        now = self.adapter.now()
        cached = self._cached
        if cached is not None and cached[0] == now and self.state_override is None:
            return cached[1]
        state = self.state_override() if self.state_override else self.adapter.state()
        partner, behaviour = self._partner, self._behaviour
        if state.partner != partner or state.behaviour != behaviour:
            if type(state) is RobotState:
                # Fast path: one constructor call, not two dataclasses.replace
                # (each re-reads every field by name): the same fields, so the
                # same (equal, immutable) state as the two-step path below.
                state = RobotState(state.robot_id, state.pose, state.heading, state.time,
                                   state.held_item, partner, behaviour)
            else:  # a subclass keeps its own type and fields: the general path
                if state.partner != partner:
                    state = state.with_partner(partner)
                if state.behaviour != behaviour:
                    state = state.running(behaviour)
        self._cached = (now, state)
        return state

    def forget_state(self) -> None:
        """Drop the cached state (after a command that changes it at once, e.g. grip)."""
        self._cached = None

    def now(self) -> float:
        return self.adapter.now()

    def next_seq(self) -> int:
        self._seq += 1
        return self._seq

    def blackboard(self, owner: str) -> py_trees.blackboard.Client:
        """A blackboard client confined to this robot's namespace."""
        return py_trees.blackboard.Client(name=f"{self.robot_id}:{owner}",
                                          namespace=self.namespace)


class Action(LeanBehaviour):
    """Base of action primitives: ``ctx`` is bound in :meth:`setup`.

    A :class:`~mapfocus.bt.lean.LeanBehaviour`: a genuine py_trees behaviour
    with py_trees' tick semantics that skips its per-tick bookkeeping (the
    per-robot tick is a hot path; see :mod:`mapfocus.bt.lean`).
    """

    __slots__ = ("ctx",)

    primitive: ClassVar[str] = ""
    params: ClassVar[Mapping[str, Param]] = {}

    def __init__(self, name: str, ctx: RobotContext, **params: Any) -> None:
        super().__init__(name)
        self.ctx = ctx
        self.configure(**params)

    def configure(self, *args: Any, **params: Any) -> None:
        """Keep the (validated) parameters; subclasses override."""

    def _steer(self, target: Point, speed: float, tolerance: float) -> Status:
        pose = self.ctx.state().pose
        d = distance2d(pose, target)
        if d <= tolerance:
            self.ctx.adapter.drive(0.0, 0.0)
            return _SUCCESS
        v = min(speed, d / 0.05) / d  # never overshoot in one 50 ms step
        self.ctx.adapter.drive((target.x - pose.x) * v, (target.y - pose.y) * v)
        return _RUNNING


def _nearest(objs: tuple[WorldObject, ...] | Any, pose: Point) -> WorldObject | None:
    best, best_d = None, math.inf
    for o in objs:
        if isinstance(o.location, Everywhere):
            continue
        d = distance2d(o.location, pose)
        if d < best_d or (d == best_d and best is not None and o.id < best.id):
            best, best_d = o, d
    return best


class Wander(Action):
    """Move at ``speed`` in a random direction, changing it every ``turn_every``
    s, and at once when the GPS says the robot made less than a third of the
    commanded way over the last ``stuck_after`` s (a wall, which the range
    scanners do not see, or a crowd)."""

    primitive = "wander"
    params = builtin_params("wander")

    def configure(self, *, speed: float = 0.3, turn_every: float = 2.0,
                  stuck_after: float = 1.0) -> None:
        self.speed, self.turn_every, self.stuck_after = speed, turn_every, stuck_after
        self._heading, self._next_turn = 0.0, -math.inf
        self._check: tuple[float, float, float] | None = None  # (time, x, y)

    def initialise(self) -> None:
        self._next_turn = -math.inf
        self._check = None

    def _stuck(self, now: float) -> bool:
        pose = self.ctx.state().pose
        check = self._check
        if check is None or now - check[0] >= self.stuck_after:
            self._check = (now, pose.x, pose.y)
            if check is not None:
                made = math.hypot(pose.x - check[1], pose.y - check[2])
                return made < self.speed * (now - check[0]) / 3
        return False

    def update(self) -> Status:
        now = self.ctx.now()
        if now >= self._next_turn or self._stuck(now):
            self._heading = float(self.ctx.rng.uniform(-math.pi, math.pi))
            self._next_turn = now + self.turn_every
        self.ctx.adapter.drive(self.speed * math.cos(self._heading),
                               self.speed * math.sin(self._heading))
        return _RUNNING


class MoveToNearest(Action):
    """Move toward the nearest focused object of ``type``; SUCCESS within
    ``tolerance``, FAILURE when the focused map holds none."""

    primitive = "move_to_nearest"
    params = builtin_params("move_to_nearest")

    def configure(self, *, type: str, speed: float = 0.4, tolerance: float = 0.2) -> None:
        self.type, self.speed, self.tolerance = type, speed, tolerance

    def update(self) -> Status:
        objs = self.ctx.focused_map.of_type(self.type)
        work = self.ctx.work
        if work is not None:  # a selection: every object of the type is examined
            work.objects += len(objs)
        target = _nearest(objs, self.ctx.state().pose)
        if target is None:
            self.ctx.adapter.drive(0.0, 0.0)
            return _FAILURE
        assert isinstance(target.location, Point)
        return self._steer(target.location, self.speed, self.tolerance)


class MoveToHome(MoveToNearest):
    """Move toward the home area (the nearest focused ``home`` object)."""

    primitive = "move_to_home"
    params = builtin_params("move_to_home")

    def configure(self, *, speed: float = 0.4, tolerance: float = 0.3,
                  type: str = "home") -> None:
        super().configure(type="home", speed=speed, tolerance=tolerance)


class FollowPartner(Action):
    """Keep within ``distance`` of my partner (from the focused map); FAILURE
    when I have no partner or cannot see it."""

    primitive = "follow_partner"
    params = builtin_params("follow_partner")

    def configure(self, *, distance: float = 0.5, speed: float = 0.4) -> None:
        self.distance, self.speed = distance, speed

    def update(self) -> Status:
        partner = self.ctx.state().partner
        mate = None if partner is None else self.ctx.focused_map.get(partner)
        if mate is None or not isinstance(mate.location, Point):
            self.ctx.adapter.drive(0.0, 0.0)
            return _FAILURE
        self._steer(mate.location, self.speed, self.distance)
        return _RUNNING


class CatchItem(Action):
    """Close the gripper: SUCCESS if the gripper sensor says something is caught."""

    primitive = "catch_item"

    def update(self) -> Status:
        self.ctx.adapter.drive(0.0, 0.0)
        caught = self.ctx.adapter.grip()
        self.ctx.forget_state()
        return _SUCCESS if caught else _FAILURE


class ReleaseItem(Action):
    """Open the gripper."""

    primitive = "release_item"

    def update(self) -> Status:
        self.ctx.adapter.release()
        self.ctx.forget_state()
        return _SUCCESS


class StopMoving(Action):
    """Stop moving (SUCCESS at once)."""

    primitive = "stop"

    def update(self) -> Status:
        self.ctx.adapter.drive(0.0, 0.0)
        return _SUCCESS


class Wait(Action):
    """Stand still for ``seconds`` of the robot's clock, then SUCCESS."""

    primitive = "wait"
    params = builtin_params("wait")

    def configure(self, *, seconds: float) -> None:
        self.seconds = seconds
        self._until = 0.0

    def initialise(self) -> None:
        self._until = self.ctx.now() + self.seconds

    def update(self) -> Status:
        self.ctx.adapter.drive(0.0, 0.0)
        return _SUCCESS if self.ctx.now() >= self._until else _RUNNING


def _value_of(arg: Any) -> Any:
    """An argument's value now: a bound expression is evaluated, a plain value
    (an action built in code) is itself."""
    return arg.value() if isinstance(arg, BoundExpr) else arg


class SetVariable(Action):
    """Set my variable ``var`` (declared under ``variables:``) to the value of
    the expression ``value``, evaluated now on my focused map and state, then
    SUCCESS; ``none`` clears it. Every robot has its own variables.

    The variable keeps its kind (:func:`~mapfocus.lang.variables.stored_value`):
    a whole number goes into an ``int`` as an int, a point as a ``Point``;
    a value it cannot hold (``2.5`` for an ``int``, a point at ``inf``) is
    neither rounded nor stored: FAILURE, and the variable keeps its value."""

    primitive = "set"
    params = builtin_params("set")

    def configure(self, *, var: str, value: Any) -> None:
        self.var, self.value = var, value

    def update(self) -> Status:
        value = _value_of(self.value)
        kind = self.value.kind if isinstance(self.value, BoundExpr) else None
        if kind is not None:
            try:
                value = stored_value(kind, value)
            except ValueError:
                return _FAILURE
        self.ctx.variables[self.var] = value
        return _SUCCESS


class MoveTo(Action):
    """Move toward ``target``, evaluated on every tick: an object's id, which I
    go to where my focused map has it now, or a point. SUCCESS within
    ``tolerance``; FAILURE when the target is none, not in my focused map, or
    located EveryWhere."""

    primitive = "move_to"
    params = builtin_params("move_to")
    #: The object type the target must have (None: any), see :class:`GoTo`.
    of_type: ClassVar[str | None] = None

    def configure(self, *, target: Any, speed: float = 0.4, tolerance: float = 0.2) -> None:
        self.target, self.speed, self.tolerance = target, speed, tolerance

    def place(self) -> Point | None:
        """Where the target is now, by my focused map (None: nowhere I know)."""
        target = _value_of(self.target)
        if isinstance(target, Point):
            return target
        if isinstance(target, tuple):  # the condition language's points: (x, y, z) floats
            return Point(*target)
        if not isinstance(target, str):
            return None
        obj = self.ctx.focused_map.get(target)
        if obj is None or not isinstance(obj.location, Point) or (
                self.of_type is not None and obj.type != self.of_type):
            return None
        return obj.location

    def update(self) -> Status:
        at = self.place()
        if at is None:
            self.ctx.adapter.drive(0.0, 0.0)
            return _FAILURE
        return self._steer(at, self.speed, self.tolerance)


class GoTo(MoveTo):
    """Go within ``distance`` of the robot ``robot`` (an id expression), where my
    focused map has it now; SUCCESS once there, FAILURE when the id is none or
    names no robot in my focused map."""

    primitive = "go_to"
    params = builtin_params("go_to")
    of_type = "robot"

    def configure(self, *, robot: Any, distance: float = 0.6,  # type: ignore[override]
                  speed: float = 0.4) -> None:
        super().configure(target=robot, speed=speed, tolerance=distance)


class SendMessage(Action):
    """Send a message of type ``message`` to ``to`` (``"*"``: everyone, the
    default; ``partner``: my mate, FAILURE when I have none; or an
    expression giving a robot id, e.g. ``me.partner`` or ``var.mate``),
    with ``fields`` (field -> expression, evaluated on my focused map when
    it runs; given, it must give exactly the fields the message declares),
    then SUCCESS. FAILURE when the recipient's expression gives no id."""

    primitive = "send"
    params = builtin_params("send")

    def configure(self, *, message: str, to: str | BoundExpr = "*",
                  fields: Mapping[str, Any] | None = None) -> None:
        self.message, self.to = message, to
        self.fields = dict(fields or {})

    def update(self) -> Status:
        to: Any = self.to
        if isinstance(to, BoundExpr):
            to = to.value()
        elif to == "partner":
            to = self.ctx.state().partner
        if not isinstance(to, str) or not to:
            return _FAILURE  # nobody to send it to (no partner, a variable still none)
        fields = {k: _field_value(v.value() if isinstance(v, BoundExpr) else v)
                  for k, v in self.fields.items()}
        self.ctx.adapter.send(Message(self.message, self.ctx.robot_id,
                                      None if to == "*" else to, fields, self.ctx.now(),
                                      self.ctx.next_seq()))
        return _SUCCESS


def _field_value(value: Any) -> Any:
    """A field's value as a message carries it: the condition language's
    numbers are floats, so a whole number goes as an int (an ``int`` field
    takes it, a ``float`` field too); a point as a tuple of floats."""
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if isinstance(value, tuple) and not all(math.isfinite(c) for c in value):
        return None  # a point of bad coordinates is no point: the field is unset
    return value


def build_action(actions: ActionRegistry, name: str, node_name: str, ctx: RobotContext,
                 params: Mapping[str, Any]) -> Action:
    """The leaf for action ``name`` of ``actions``: its implementation, with the
    manifest's defaults for the parameters the behaviour file left out."""
    manifest = actions.manifest(name)
    cls = actions.implementation(name)
    kwargs = {k: p.default for k, p in manifest.params.items() if not p.required}
    kwargs.update(params)
    action: Action = cls(node_name, ctx, **kwargs)
    return action
