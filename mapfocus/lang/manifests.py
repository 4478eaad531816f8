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
['approach_peer', 'catch_item', 'cb_protocol', 'enter_home']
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

    ``ports`` says which ``str`` parameters name a part of a protocol (an
    ``input`` or a ``state`` of the role that the ``protocol`` and ``role``
    parameters name), so that ``mapfocus validate`` checks them against the
    protocol's declaration:

    >>> dict(ActionRegistry.with_builtins().manifest("protocol_input").ports)
    {'input': 'input', 'until': 'state'}
    """

    name: str
    params: Mapping[str, Param] = field(default_factory=dict)
    doc: str = ""
    implementation: str | type = ""
    requires: tuple[str, ...] = ()
    ports: Mapping[str, str] = field(default_factory=dict)


ActionT = TypeVar("ActionT")


def _m(name: str, impl: str, doc: str, *, requires: tuple[str, ...] = (),
       ports: Mapping[str, str] | None = None, **params: Param) -> ActionManifest:
    return ActionManifest(name, params, inspect.cleandoc(doc), impl, requires, ports or {})


_A, _C = "mapfocus.robot.actions:", "mapfocus.robot.coop:"
_SPEED = Param("float", 0.4, min=0.0, doc="m/s")
# The protocol primitives name what they drive: checked against protocols: by validate.
_PROTOCOL = Param("str", doc="a protocol declared under protocols:")
_ROLE = Param("str", doc="one of its roles")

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
        ``none`` clears it. Every robot has its own variables. The variable
        keeps its kind: a whole number goes into an ``int`` as an int (``var.n
        + 1`` gives 1, not 1.0); a value it cannot hold (``var.n / 2`` for an
        odd ``n``) is never rounded nor stored: FAILURE, the variable as it
        was (round with ``floor``/``ceil``).""",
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
    _m("protocol_input", _C + "ProtocolInput", """
        Deliver input ``input`` to my machine for role ``role`` of protocol
        ``protocol`` (declared under ``protocols:``), if its state has a
        transition on it; with ``until``, then RUNNING until the role is in
        state ``until`` (SUCCESS), else SUCCESS when a transition fired and
        FAILURE when none did. With ``stop`` I stand still meanwhile (the
        paper's Call: broadcast a help call and wait for a mate).""",
       ports={"input": "input", "until": "state"},
       protocol=_PROTOCOL, role=_ROLE, input=Param("str", doc="the input's name"),
       until=Param("str", "", doc="a state of the role to wait for ('': do not wait)"),
       stop=Param("bool", True, doc="stand still while running")),
    _m("protocol_wait", _C + "ProtocolWait", """
        Stand still while my role ``role`` of ``protocol`` is in state
        ``state``: SUCCESS once the condition ``until`` holds, FAILURE as soon
        as the role is in another state (WaitForAMate: until my mate has
        declared its support and is near).""",
       ports={"state": "state"},
       protocol=_PROTOCOL, role=_ROLE, state=Param("str", doc="the state to wait in"),
       until=Param("expr", result="bool", doc="a condition: done waiting")),
    _m("protocol_answer", _C + "ProtocolAnswer", """
        Answer one of the offers my role ``role`` of ``protocol`` holds (its
        ``offers:``, e.g. open help calls): SUCCESS at once when the role has
        a peer already. With ``agree`` the offer is the one the Selector's
        game chose (``choose:``: its verdict is final, so a chosen offer that
        is no longer open is not answered), or, on a decision without a game,
        the one the game among me and the mates I see gives me, each player's
        utility being the role's ``bid``;
        input ``accept`` is delivered with that offer (``msg``, with
        ``msg.bid``): SUCCESS when a transition took it, FAILURE when none
        did; when the game gives me nothing I stay silent (FAILURE: a mate
        takes it). Without ``agree``, input ``decline`` answers the first
        offer (FAILURE). FAILURE when there is no offer.""",
       ports={"accept": "input", "decline": "input"}, protocol=_PROTOCOL, role=_ROLE,
       agree=Param("bool", True, doc="false: always decline"),
       accept=Param("str", "accept", doc="the input that accepts an offer"),
       decline=Param("str", "decline", doc="the input that declines one")),
    _m("approach_peer", _C + "ApproachPeer", """
        Go within ``distance`` of my partner (GoToMate): RUNNING, standing
        still, while my role ``role`` of ``protocol`` is in state ``waiting``;
        FAILURE when it is in neither ``waiting`` nor ``engaged``; when my
        partner is out of sight, toward the point ``fallback`` (e.g. where it
        called from); SUCCESS once there.""",
       ports={"waiting": "state", "engaged": "state"}, protocol=_PROTOCOL, role=_ROLE,
       waiting=Param("str", doc="the state in which I wait, standing still"),
       engaged=Param("str", doc="the state in which I go to my partner"),
       fallback=Param("expr", result="point", doc="where to go when it is out of sight"),
       distance=Param("float", 0.6, min=0.0, doc="m"), speed=_SPEED),
    _m("follow_peer", _C + "FollowPeer", """
        Follow my partner, keeping ``distance`` (Support), while my role
        ``role`` of ``protocol`` is in state ``engaged``: RUNNING; SUCCESS,
        standing still, once it is in another state (the partnership is
        over).""",
       ports={"engaged": "state"}, protocol=_PROTOCOL, role=_ROLE,
       engaged=Param("str", doc="the state in which I follow"),
       distance=Param("float", 0.5, min=0.0, doc="m"), speed=_SPEED),
    _m("enter_home", _C + "EnterHome", """
        EnterHomeArea: go into the home area, drop the item, and deliver input
        ``input`` to my role ``role`` of ``protocol`` (which releases the mate).

        The item is dropped once the robot is within ``tolerance`` of the home's
        centre, or ``depth`` inside its edge (by the home object's ``radius``,
        when the camera reports one), whichever is reached first: a second pair
        can then drop beside the first instead of queueing for the centre.""",
       requires=("camera", "gripper"), ports={"input": "input"},
       protocol=_PROTOCOL, role=_ROLE,
       input=Param("str", "finish", doc="the input that ends my part"),
       speed=Param("float", 0.3, min=0.0, doc="m/s"),
       tolerance=Param("float", 0.2, min=0.0, doc="m from the centre"),
       depth=Param("float", math.inf, min=0.0, doc="m inside the edge (inf: the centre only)")),
    _m("give_up", _C + "GiveUp", """
        GiveUp: drop the item I hold and deliver input ``input`` to my role
        ``role`` of ``protocol`` (withdrawing my call: whoever answered is
        dismissed, a confirmed mate released): after waiting in vain I am free
        to help the others, so that a team in which everyone holds an item does
        not wait forever.""",
       ports={"input": "input"}, protocol=_PROTOCOL, role=_ROLE,
       input=Param("str", "finish", doc="the input that ends my part")),
    _m("cb_protocol", _C + "RunProtocol", """
        The guard of a CB role, made from the CB's ``protocol:`` section: runs
        my machines of ``protocol`` (with the CB's parameters ``params``),
        RUNNING while my role ``role`` is in a state that does not abort,
        FAILURE once it enters one with ``aborts: true`` (my mate was lost).""",
       protocol=_PROTOCOL, role=_ROLE, cb=Param("str", "", doc="the CB"),
       params=Param("fields", {}, doc="the protocol's parameters, by name")),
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
