"""Manifests of the action primitives: what the language knows of an action.

BehaviorTree.CPP verifies a tree against the *manifest* of each node type
(its name and typed ports) that its factory holds, never against the C++
class behind it. mapfocus does the same: an :class:`ActionManifest` gives an
action's name, its typed parameters (:class:`~mapfocus.focus.metrics.Param`)
and its documentation, and the rule language checks behaviour files against
manifests alone. The implementation (a py_trees behaviour in
:mod:`mapfocus.robot.actions` or :mod:`mapfocus.robot.coop`, or a plugin's
class) is named by the manifest and loaded only when a robot is compiled, so
checking files never imports py_trees or the robot layer.

The built-in manifests below are the one source of the built-in actions'
names and parameters: the implementing classes take their ``params`` from
here (:func:`builtin_params`), and a test checks that every manifest's
implementation resolves to a class declaring the same name.

>>> reg = ActionRegistry.with_builtins()
>>> reg.names()[:4]
['answer_call', 'call_for_help', 'catch_item', 'cb_watch_mate']
>>> sorted(reg.spec("move_to_nearest"))
['speed', 'tolerance', 'type']
>>> reg.manifest("wander").implementation
'mapfocus.robot.actions:Wander'
"""

from __future__ import annotations

import importlib
import inspect
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from mapfocus.errors import RegistryError
from mapfocus.focus.metrics import Param
from mapfocus.registry import Registry

__all__ = [
    "BUILTIN_ACTION_MANIFESTS",
    "DEFAULT_ACTIONS",
    "ActionManifest",
    "ActionRegistry",
    "builtin_params",
    "manifest_of",
    "resolve",
]


@dataclass(frozen=True)
class ActionManifest:
    """Name, typed parameters and documentation of one action primitive.

    ``implementation`` is what builds the leaf: either a ``"module:Class"``
    string, imported on first use (the built-ins, so that the language never
    imports them), or the class itself (a plugin that registered its class).
    ``requires`` names the capabilities a robot needs to perform it
    (:data:`mapfocus.lang.scenario.CAPABILITIES`: ``gripper``, ``camera``):
    ``mapfocus validate`` reports a behaviour that uses it in the rules of a
    robot type that lacks one (a plugin class declares ``requires`` too).

    >>> ActionRegistry.with_builtins().manifest("catch_item").requires
    ('gripper',)
    """

    name: str
    params: Mapping[str, Param] = field(default_factory=dict)
    doc: str = ""
    implementation: str | type = ""
    requires: tuple[str, ...] = ()


ActionT = TypeVar("ActionT")


def _m(name: str, impl: str, doc: str, *, requires: tuple[str, ...] = (),
       **params: Param) -> ActionManifest:
    return ActionManifest(name, params, inspect.cleandoc(doc), impl, requires)


_A, _C = "mapfocus.robot.actions:", "mapfocus.robot.coop:"
_SPEED = Param("float", 0.4, min=0.0, doc="m/s")

BUILTIN_ACTION_MANIFESTS: tuple[ActionManifest, ...] = (
    _m("wander", _A + "Wander", """
        Move at ``speed`` in a random direction, changing it every ``turn_every``
        s, and at once when the GPS says the robot made less than a third of the
        commanded way over the last ``stuck_after`` s (a wall, which the range
        scanners do not see, or a crowd).""",
       speed=Param("float", 0.3, min=0.0, doc="m/s"),
       turn_every=Param("float", 2.0, min=0.01, doc="seconds between turns"),
       stuck_after=Param("float", 1.0, min=0.01,
                         doc="seconds of too little progress before turning")),
    _m("move_to_nearest", _A + "MoveToNearest", """
        Move toward the nearest focused object of ``type``; SUCCESS within
        ``tolerance``, FAILURE when the focused map holds none.""",
       type=Param("type", doc="object type"), speed=_SPEED,
       tolerance=Param("float", 0.2, min=0.0, doc="arrival distance, m")),
    _m("move_to_home", _A + "MoveToHome",
       "Move toward the home area (the nearest focused ``home`` object).",
       requires=("camera",),  # only the camera senses the home area
       speed=_SPEED, tolerance=Param("float", 0.3, min=0.0, doc="arrival distance, m")),
    _m("follow_partner", _A + "FollowPartner", """
        Keep within ``distance`` of my partner (from the focused map); FAILURE
        when I have no partner or cannot see it.""",
       distance=Param("float", 0.5, min=0.0, doc="m"), speed=_SPEED),
    _m("catch_item", _A + "CatchItem",
       "Close the gripper: SUCCESS if the gripper sensor says something is caught.",
       requires=("gripper",)),
    _m("release_item", _A + "ReleaseItem", "Open the gripper.", requires=("gripper",)),
    _m("stop", _A + "StopMoving", "Stop moving (SUCCESS at once)."),
    _m("wait", _A + "Wait", "Stand still for ``seconds`` of the robot's clock, then SUCCESS.",
       seconds=Param("float", min=0.0, doc="how long")),
    _m("set", _A + "SetVariable", """
        Set my variable ``var`` (declared under ``variables:``) to the value of
        the expression ``value``, evaluated now on my focused map and state
        (e.g. ``nearest item where held_by == none``), then SUCCESS. The value
        is checked against the variable's kind when the file is validated;
        ``none`` clears it. Every robot has its own variables.""",
       var=Param("variable", doc="a declared variable"),
       value=Param("expr", result="=var", doc="an expression of the variable's kind")),
    _m("move_to", _A + "MoveTo", """
        Move toward ``target``, an expression evaluated on every tick: an
        object's id (``var.target``, ``nearest item where held_by == none``),
        which I go to where my focused map has it now, or a point. SUCCESS
        within ``tolerance``; FAILURE when the target is none, not in my
        focused map, or located EveryWhere.""",
       target=Param("expr", result="place", doc="an object's id or a point"),
       speed=_SPEED, tolerance=Param("float", 0.2, min=0.0, doc="arrival distance, m")),
    _m("go_to", _A + "GoTo", """
        Go within ``distance`` of the robot ``robot`` (an expression of kind id:
        ``var.mate``, ``argmin(robot where holding != none, distance)``), where
        my focused map has it now; SUCCESS once there, FAILURE when the id is
        none or names no robot in my focused map.""",
       robot=Param("expr", result="id", doc="a robot's id"),
       distance=Param("float", 0.6, min=0.0, doc="m"), speed=_SPEED),
    _m("send", _A + "SendMessage", """
        Send a message of type ``message`` to ``to`` (``"*"``: everyone, the
        default; ``partner``: my mate, FAILURE when I have none; or an
        expression giving a robot id, e.g. ``me.partner`` or ``var.mate``),
        with ``fields`` (field -> expression, evaluated on my focused map when
        it runs; given, it must give exactly the fields the message declares),
        then SUCCESS. FAILURE when the recipient's expression gives no id.""",
       message=Param("message", doc="declared message type"),
       to=Param("recipient", "*", doc="'*' for everyone, 'partner', or an id expression"),
       fields=Param("fields", {}, doc="field -> expression of the condition language")),
    _m("call_for_help", _C + "CallForHelp",
       "Call: broadcast a help call about the item I hold; SUCCESS when a mate is confirmed."),
    _m("wait_for_mate", _C + "WaitForMate",
       "WaitForAMate: stand still until the confirmed mate has declared its support "
       "(its first heartbeat was heard) and is within ``distance``.",
       distance=Param("float", 0.8, min=0.0, doc="m")),
    _m("answer_call", _C + "AnswerCall", """
        AnswerYes / AnswerNo: choose among the calls in view by the game with the
        idle mates I see (utility: minus the distance to the caller), and answer.""",
       agree=Param("bool", True, doc="false: always answer no")),
    _m("go_to_mate", _C + "GoToMate",
       "GoToMate: wait for the leader's confirm, then go within ``distance`` of it.",
       distance=Param("float", 0.6, min=0.0, doc="m"), speed=_SPEED),
    _m("support", _C + "Support",
       "Support: follow the leader, keeping ``distance``, until it releases me.",
       distance=Param("float", 0.5, min=0.0, doc="m"), speed=_SPEED),
    _m("enter_home", _C + "EnterHome", """
        EnterHomeArea: go into the home area, drop the item, release the mate.

        The item is dropped once the robot is within ``tolerance`` of the home's
        centre, or ``depth`` inside its edge (by the home object's ``radius``,
        when the camera reports one), whichever is reached first: a second pair
        can then drop beside the first instead of queueing for the centre.""",
       requires=("camera", "gripper"),
       speed=Param("float", 0.3, min=0.0, doc="m/s"),
       tolerance=Param("float", 0.2, min=0.0, doc="m from the centre"),
       depth=Param("float", math.inf, min=0.0, doc="m inside the edge (inf: the centre only)")),
    _m("give_up", _C + "GiveUp", """
        GiveUp: drop the item I hold and withdraw my call (dismissing whoever
        answered, releasing a confirmed mate): after waiting in vain I am free
        to help the others, so that a team in which everyone holds an item does
        not wait forever."""),
    _m("cb_watch_mate", _C + "WatchMate", """
        The guard of a CB role: RUNNING while the partnership stands (or is being
        formed), FAILURE once the leader's mate is lost; sets the handshake's timing.""",
       mate_lost=Param("float", 5.0, min=0.0), cb=Param("str", ""), role=Param("str", ""),
       leader=Param("bool", False), answer_window=Param("float", 1.0, min=0.0),
       call_timeout=Param("float", 10.0, min=0.0),
       confirm_timeout=Param("float", 5.0, min=0.0)),
)
_BUILTIN = {m.name: m for m in BUILTIN_ACTION_MANIFESTS}


def builtin_params(name: str) -> Mapping[str, Param]:
    """The parameters of built-in action ``name``: what its class declares.

    >>> sorted(builtin_params("wait"))
    ['seconds']
    """
    return _BUILTIN[name].params


def manifest_of(action: Any) -> ActionManifest:
    """The manifest of an action class that declares ``primitive`` and ``params``
    (how a plugin registers its own py_trees behaviour)."""
    name = getattr(action, "primitive", "")
    if not name:
        raise RegistryError(f"{getattr(action, '__name__', action)!r} has no 'primitive' name")
    return ActionManifest(name, dict(getattr(action, "params", {})),
                          inspect.cleandoc(action.__doc__ or ""), action,
                          tuple(getattr(action, "requires", ())))


def resolve(manifest: ActionManifest) -> Any:
    """The implementation a manifest names, imported on first use."""
    impl = manifest.implementation
    if not isinstance(impl, str):
        return impl
    module, _, qualname = impl.partition(":")
    try:
        obj: Any = importlib.import_module(module)
        for part in qualname.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise RegistryError(f"action '{manifest.name}': cannot load {impl!r}: {exc}") from exc
    return obj


class ActionRegistry(Registry[ActionManifest]):
    """Named action manifests: what behaviour files may use, with typed parameters.

    A :class:`~mapfocus.registry.Registry` of :class:`ActionManifest`, filled
    from the ``mapfocus.actions`` entry-point group. :meth:`register` takes a
    manifest or an action class (its ``primitive``, ``params`` and docstring
    become the manifest), so it serves as a class decorator:

    >>> reg = ActionRegistry()
    >>> @reg.register
    ... class Beep:
    ...     "Beep once."
    ...     primitive = "beep"
    ...     params = {"volume": Param("float", 1.0, min=0.0)}
    >>> reg.names(), reg.doc("beep"), reg.implementation("beep") is Beep
    (['beep'], 'Beep once.', True)
    """

    kind = "action"
    plugin_kind = "actions"

    def __init__(self, manifests: Iterable[ActionManifest] = ()) -> None:
        super().__init__()
        for manifest in manifests:
            self.register(manifest)

    @classmethod
    def with_builtins(cls) -> ActionRegistry:
        """A registry of the built-in actions only (no installed plugins)."""
        return cls(BUILTIN_ACTION_MANIFESTS)

    def register(self, action: ActionT) -> ActionT:
        """Register a manifest, or an action class under its ``primitive`` name;
        returns its argument, so it serves as a class decorator."""
        manifest = action if isinstance(action, ActionManifest) else manifest_of(action)
        self.add(manifest.name, manifest)
        return action

    def manifest(self, name: str) -> ActionManifest:
        """The manifest of action ``name`` (:class:`RegistryError` if unknown)."""
        return self.get(name)

    def manifests(self) -> list[ActionManifest]:
        """Every manifest, sorted by name."""
        return [m for _, m in self.items()]

    def spec(self, name: str) -> Mapping[str, Param] | None:
        """The typed parameters of action ``name``, or None if there is no such action."""
        m = self.find(name)
        return None if m is None else m.params

    def doc(self, name: str) -> str:
        return self.get(name).doc

    def implementation(self, name: str) -> Any:
        """The class that builds action ``name`` (imported now if named by a string)."""
        return resolve(self.manifest(name))


DEFAULT_ACTIONS = ActionRegistry.with_builtins().defer_plugins()
"""The actions of the default bundle (:meth:`mapfocus.lang.plugins.Plugins.default`):
the built-ins and, loaded on first use, the installed plugins'. Do not register
into it; pass a bundle of your own instead (``Plugins.builtin()`` and register)."""
