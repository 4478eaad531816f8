"""Scenario files: the arena, the items, the team and its sensors, in YAML.

A scenario (``kind: scenario``) says everything the simulator needs that is
not coordination: the 10 x 10 m arena with the home area in a corner, the
items scattered at random from the seed, the robot types (size, speed,
sensor suite and noise, rule set) and the team, the radio, the task rule's
support radius, the time limit, and whether focus is on. The coordination
itself lives in the rule files the scenario names.

This module holds the data model (frozen dataclasses, what
:func:`load_scenario` returns and what :mod:`mapfocus.sim` consumes) and
the loader with its diagnostics.

>>> sc = Scenario(name="tiny", robot_types={"bot": RobotType("bot")},
...               team=TeamSpec(size=3, mix=("bot",)))
>>> [r.id for r in sc.robots()]
['r0', 'r1', 'r2']
>>> sc.with_overrides(robots=12).robots()[-1].id
'r11'
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

from mapfocus.diagnostics import Diagnostic, Diagnostics, Mark, did_you_mean
from mapfocus.errors import ConfigError
from mapfocus.focus.metrics import MetricRegistry
from mapfocus.lang.compute import DEFAULT_COSTS, SCHEDULES, WORK_KINDS, ComputeCosts
from mapfocus.lang.faultspec import (
    FAULT_PARAMETERS,
    FAULTS_SCHEMA,
    FaultSpec,
    Vocabulary,
    build_faults,
    check_faults,
    override_fault,
)
from mapfocus.lang.manifests import ActionRegistry
from mapfocus.lang.plugins import Plugins, bundle
from mapfocus.lang.rules import RuleSet, check_rules, load_rules
from mapfocus.lang.schema import (
    INVALID,
    Bool,
    Custom,
    Field,
    Float,
    Int,
    Invalid,
    List,
    Map,
    MapOf,
    Null,
    OneOf,
    Str,
    describe_node,
)
from mapfocus.lang.schema import Any as AnyValue
from mapfocus.lang.yamlsource import MapNode, Node, ScalarNode, SeqNode, load_yaml
from mapfocus.model.perception import DEFAULT_FOV_DEGREES, CameraSpec

__all__ = [
    "BACKGROUND_RATE_MAX",
    "CAPABILITIES",
    "CORNERS",
    "DYNAMIC_RATE_MAX",
    "NOISE_MAX",
    "RETENTION_MAX",
    "SCALED_RADIO_RANGE",
    "SCENARIO_SCHEMA",
    "SCENARIO_VERSIONS",
    "AblationSpec",
    "ArenaSpec",
    "BackgroundTrafficSpec",
    "ComputeSpec",
    "Corner",
    "DynamicItemsSpec",
    "FaultSpec",
    "FocusSpec",
    "GpsSpec",
    "GripperSpec",
    "ItemsSpec",
    "RadioSpec",
    "RangeSpec",
    "RobotEntry",
    "RobotType",
    "Scenario",
    "TaskSpec",
    "TeamSpec",
    "check_scenario",
    "load_scenario",
    "load_scenario_text",
    "resolve_path",
]

#: The radio range (m) of a scenario scaled to a larger team at its density
#: (``scale_arena``; the shipped scenario's radio reaches the whole arena).
SCALED_RADIO_RANGE = 10.0

#: The capabilities a scenario declares per robot type: the devices a type may
#: lack (``gripper: none``, ``camera: none``). Action manifests name them in
#: ``requires`` (:class:`~mapfocus.lang.manifests.ActionManifest`).
CAPABILITIES: tuple[str, ...] = ("camera", "gripper")

Corner = Literal["sw", "se", "nw", "ne"]
#: The corners the home area can be in.
CORNERS: tuple[str, ...] = get_args(Corner)


@dataclass(frozen=True)
class ArenaSpec:
    """A rectangular walled arena (m) with the home area in a corner."""

    width: float = 10.0
    height: float = 10.0
    home_corner: Corner = "sw"
    home_size: float = 2.0  # side of the square home area (m)
    wall_thickness: float = 0.1


@dataclass(frozen=True)
class ItemsSpec:
    """The pucks: ``count`` scattered at random (from the seed) outside the
    home area at least ``margin`` m from the walls, or at ``positions``."""

    count: int = 10
    radius: float = 0.1
    mass: float = 0.5
    margin: float = 0.5
    positions: tuple[tuple[float, float], ...] | None = None


@dataclass(frozen=True)
class GpsSpec:
    """GPS-like device: position in room coordinates, Gaussian ``noise`` (m, sd)."""

    period: float = 0.1
    noise: float = 0.0

    def __post_init__(self) -> None:
        _check_noise(self.noise)


@dataclass(frozen=True)
class GripperSpec:
    """Gripper with its caught-something sensor: grasps an item whose centre
    is within ``reach`` m of the robot's edge."""

    reach: float = 0.15


@dataclass(frozen=True)
class RangeSpec:
    """``count`` range scanners evenly on the perimeter: distance to other
    robots (not walls, not items) up to ``range`` m, Gaussian ``noise`` (m, sd)."""

    count: int = 12
    range: float = 1.0
    period: float = 0.05
    noise: float = 0.0

    def __post_init__(self) -> None:
        _check_noise(self.noise)


#: The largest sensor noise (sd, m) a scenario may declare (see ``_NOISE``).
NOISE_MAX = 1000.0


def _check_noise(noise: float) -> None:
    """A spec built in Python (not from a file, which the schema checks) with
    a noise the simulator cannot use: refused here, not as an overflow later."""
    if not 0.0 <= noise <= NOISE_MAX:  # NaN fails too
        raise ValueError(f"sensor noise must be in [0, {NOISE_MAX:g}] m, not {noise!r}")


@dataclass(frozen=True)
class RadioSpec:
    """Communication device: broadcast and unicast within ``range`` m (None:
    the whole arena), delivered after ``latency`` s, each delivery lost with
    probability ``loss``; at most ``bandwidth`` messages per second sent per
    robot (None: unlimited; the excess waits in the device's queue). With
    ``beacon`` every message carries its sender's GPS fix (``position``), so
    robots learn where their partners are even out of camera view. A robot's
    radio receiver keeps each message ``retention`` s in the world model
    (:class:`~mapfocus.sim.sensors.RadioSensor`; measured from when it was
    sent), then deletes it."""

    range: float | None = None
    latency: float = 0.05
    loss: float = 0.0
    bandwidth: float | None = None
    beacon: bool = True
    retention: float = 30.0


@dataclass(frozen=True)
class BackgroundTrafficSpec:
    """Broadcasts from outside the team that no behaviour needs: ``rate``
    messages per simulated second in all (Poisson arrivals, from a generator
    of the run's seed of their own), of message kind ``kind``, each from one
    of ``senders`` outside devices (ids ``bg:<k>``) at a point drawn
    uniformly in the arena. The radio delivers them as it delivers the
    team's (range from that point, latency, loss, and a receiver that is
    stopped or deaf hears nothing; link and partition faults, which are
    between team robots, do not apply). Rate 0: none, the run as without.

    >>> BackgroundTrafficSpec().enabled, BackgroundTrafficSpec(rate=20.0).enabled
    (False, True)
    """

    rate: float = 0.0
    kind: str = "chatter"
    senders: int = 8

    @property
    def enabled(self) -> bool:
        return self.rate > 0


@dataclass(frozen=True)
class DynamicItemsSpec:
    """Items that an outside process moves or takes away: each free item (on
    the floor, not held, not inside the home area) is, per simulated second,
    moved to a free place drawn uniformly in the arena with rate
    ``relocate_rate`` and taken away for good with rate ``vanish_rate``
    (independent exponential clocks, drawn from a generator of the run's
    seed of its own). The mission is complete when every item is home or
    gone. Both 0: items stay where they are, the run as without.

    >>> DynamicItemsSpec().enabled, DynamicItemsSpec(vanish_rate=0.01).enabled
    (False, True)
    """

    relocate_rate: float = 0.0
    vanish_rate: float = 0.0

    @property
    def enabled(self) -> bool:
        return self.relocate_rate > 0 or self.vanish_rate > 0


@dataclass(frozen=True)
class ControlSpec:
    """How often a robot's mind runs, in simulated seconds: ``decide`` (its
    Selector), ``tick`` (its behaviour tree) and ``focus`` (its Map Focuser
    refocuses). None: deciding and ticking at every physics step (``dt``),
    refocusing every 0.05 s. Each is a whole number of physics steps, at
    least one (``mapfocus validate`` checks it: ``control-period``).

    >>> ControlSpec(decide=0.1).steps(0.05)
    (2, 1)
    """

    decide: float | None = None
    tick: float | None = None
    focus: float | None = None

    def steps(self, dt: float) -> tuple[int, int]:
        """Physics steps between two decisions, and between two ticks."""
        return (1 if self.decide is None else max(1, round(self.decide / dt)),
                1 if self.tick is None else max(1, round(self.tick / dt)))


@dataclass(frozen=True)
class RobotType:
    """One kind of robot: body, drive, sensors and the rule set it runs
    (``rules`` None: the scenario's). ``avoidance`` is the clearance (m) under
    which every drive command bends away from robots the range scanners see
    (0: no avoidance). ``gripper`` or ``camera`` None: the type has no such
    device (``gripper: none`` in a file); :attr:`capabilities` says what it has.

    >>> RobotType("scout", gripper=None).capabilities
    ('camera',)
    """

    name: str
    radius: float = 0.15
    mass: float = 5.0
    max_speed: float = 0.5
    rules: str | None = None
    avoidance: float = 0.15
    gps: GpsSpec = field(default_factory=GpsSpec)
    gripper: GripperSpec | None = field(default_factory=GripperSpec)
    range: RangeSpec = field(default_factory=RangeSpec)
    camera: CameraSpec | None = field(default_factory=CameraSpec)
    control: ControlSpec = field(default_factory=ControlSpec)

    @property
    def capabilities(self) -> tuple[str, ...]:
        """The :data:`CAPABILITIES` this type has, sorted: what teammates observe."""
        return tuple(c for c in CAPABILITIES if getattr(self, c) is not None)


@dataclass(frozen=True)
class RobotEntry:
    """One robot of the team; ``position``/``heading`` None: drawn from the seed."""

    id: str
    type: str
    position: tuple[float, float] | None = None
    heading: float | None = None


@dataclass(frozen=True)
class TeamSpec:
    """The team: ``size`` robots whose types cycle through ``mix`` (robot k is
    of type ``mix[k % len(mix)]``, id ``r<k>``), or an explicit ``members``
    list (then ``size`` is its length)."""

    size: int = 4
    mix: tuple[str, ...] = ()
    members: tuple[RobotEntry, ...] | None = None


@dataclass(frozen=True)
class TaskSpec:
    """The carry rule the simulation enforces: an item moves only while at
    least ``supporters`` mates that declared their support by message are
    within ``support_radius`` m of it.

    Which messages count, by kind (each declared in a rule file; left out:
    the kinds whose declaration says ``support: opens``, ``declares`` or
    ``ends``, as ``rules/messages.yaml`` does for the handshake's):

    * ``opened_by`` (the ``confirm``): the holder names a supporter -- a
      message to it with ``call`` (an id) and ``concerns`` (the item);
    * ``declared_by`` (the ``heartbeat``): the supporter's own message to the
      holder on that call; from then on it counts, and every robot in radio
      range can hear that it does;
    * ``ended_by`` (the ``release``): a message on that call from the
      supporter, or from the holder to it (or to all), ends its support.

    >>> TaskSpec().supporters, TaskSpec().declared_by is None
    (1, True)
    """

    support_radius: float = 1.2
    supporters: int = 1
    opened_by: str | None = None
    declared_by: str | None = None
    ended_by: tuple[str, ...] | None = None


@dataclass(frozen=True)
class FocusSpec:
    """Focus on or off (off: IsLocal always true) and its strength in [0, 1]
    (None: the rule set's)."""

    enabled: bool = True
    strength: float | None = None


@dataclass(frozen=True)
class ComputeSpec:
    """Bounded on-board computing: ``rate`` work units per simulated second of
    each robot's one processor, which its Map Focuser, message handling,
    behaviour tree and Selector share, and ``costs``, the units each kind of
    work costs (:mod:`mapfocus.lang.compute`); a decision is committed only
    once its work is done, after the background work charged meanwhile, the
    current behaviour running meanwhile (:mod:`mapfocus.robot.compute`).
    ``rate`` None: free computation (the default), nothing counted."""

    rate: float | None = None
    costs: ComputeCosts = field(default_factory=ComputeCosts)
    #: How the processor shares its capacity under overload
    #: (:data:`~mapfocus.lang.compute.SCHEDULES`).
    schedule: str = "shared"


@dataclass(frozen=True)
class AblationSpec:
    """Switches for taking focus apart: objects of the types in
    ``focus_exempt`` are never filtered (IsLocal always true for them, focus
    otherwise on), so that each mechanism's share of the focus effect can be
    measured; ``label`` names the variant in summaries and reports."""

    label: str = ""
    focus_exempt: tuple[str, ...] = ()


@dataclass(frozen=True)
class Scenario:
    """A whole scenario, paths resolved (``rules`` absolute or as given)."""

    name: str
    path: str = "<scenario>"
    rules: str = "rules/foraging.yaml"
    seed: int = 0
    time_limit: float = 1200.0
    dt: float = 0.05
    arena: ArenaSpec = field(default_factory=ArenaSpec)
    items: ItemsSpec = field(default_factory=ItemsSpec)
    robot_types: dict[str, RobotType] = field(default_factory=dict)
    team: TeamSpec = field(default_factory=TeamSpec)
    radio: RadioSpec = field(default_factory=RadioSpec)
    task: TaskSpec = field(default_factory=TaskSpec)
    focus: FocusSpec = field(default_factory=FocusSpec)
    compute: ComputeSpec = field(default_factory=ComputeSpec)
    ablation: AblationSpec = field(default_factory=AblationSpec)
    #: The ``faults:`` section, by name (:mod:`mapfocus.lang.faultspec`).
    faults: tuple[FaultSpec, ...] = ()
    #: ``background_traffic:``: broadcasts from outside the team.
    background: BackgroundTrafficSpec = field(default_factory=BackgroundTrafficSpec)
    #: ``dynamic_items:``: items that move or vanish on their own.
    dynamic_items: DynamicItemsSpec = field(default_factory=DynamicItemsSpec)
    #: ``params:``: values for the rule files' declared parameters, by name
    #: (:mod:`mapfocus.lang.ruleparams`); sorted (name, value) pairs.
    params: tuple[tuple[str, Any], ...] = ()
    #: The rule parameters the team's rule files declare, by name, as the
    #: loader found them (None: read from the rule files when asked, see
    #: :meth:`rule_params`): kept so that overrides are checked against them
    #: even once the files are gone (a sweep's bundle, materialized for a while).
    declared_params: Mapping[str, Any] | None = field(default=None, compare=False,
                                                      repr=False)

    def robots(self) -> tuple[RobotEntry, ...]:
        """Every robot of the team, sorted by id."""
        if self.team.members is not None:
            return tuple(sorted(self.team.members, key=lambda r: r.id))
        mix = self.team.mix or tuple(sorted(self.robot_types))
        width = len(str(max(self.team.size - 1, 0)))
        entries = [RobotEntry(f"r{k:0{width}d}", mix[k % len(mix)])
                   for k in range(self.team.size)]
        return tuple(sorted(entries, key=lambda r: r.id))

    def rules_for(self, robot_type: str) -> str:
        """The rule file robots of ``robot_type`` run."""
        return self.robot_types[robot_type].rules or self.rules

    def with_overrides(self, *, robots: int | None = None, items: int | None = None,
                       seed: int | None = None, focus: bool | None = None,
                       strength: float | None = None, time_limit: float | None = None,
                       compute_rate: float | None = None, ablation: str | None = None,
                       compute_costs: Mapping[str, float] | None = None,
                       compute_schedule: str | None = None,
                       focus_exempt: tuple[str, ...] | list[str] | None = None,
                       faults: Mapping[str, Mapping[str, Any]] | None = None,
                       radio_retention: float | None = None,
                       background_rate: float | None = None,
                       relocate_rate: float | None = None, vanish_rate: float | None = None,
                       scale_arena: bool | None = None,
                       params: Mapping[str, Any] | None = None) -> Scenario:
        """A copy with the command line's (or a sweep's) overrides applied.

        ``faults`` sets fault parameters, fault name -> parameter -> value
        (``{"cut": {"for": 30}, "down": {"after": {"delay": 5}}}``: what
        ``--set faults.cut.for=30 --set faults.down.after.delay=5`` mean; see
        :meth:`override_types`): each changed fault is checked again whole
        (:func:`~mapfocus.lang.faultspec.override_fault`), and every fault
        against the team the overrides leave.

        ``scale_arena`` (``--set scale_arena=on``) keeps the scenario's
        density when ``robots`` exceeds its team size ``n``, as ``mapfocus
        bench sim`` does: the arena's sides times ``sqrt(robots / n)``, the
        items times ``robots / n`` (rounded, placed at random), a radio range
        of :data:`SCALED_RADIO_RANGE` m; home keeps its size. At ``robots <=
        n`` it changes nothing.

        ``radio_retention`` is ``radio.retention``, ``background_rate``
        ``background_traffic.rate``, ``relocate_rate`` and ``vanish_rate``
        those of ``dynamic_items``; ``params`` sets the rule files' declared
        parameters by name (``--set params.help_call_age=5``), each checked
        against its declaration (:meth:`override_types` gives their types).

        ``compute_rate`` sets ``compute.rate`` (the declared costs kept) and
        ``compute_costs`` changes costs by kind of work
        (``--set compute_costs.object=0.5``; see :mod:`mapfocus.lang.compute`).

        Raises :class:`ValueError` for ``robots`` on a team given as an explicit
        member list, for out-of-range values, and for a fault parameter that
        is not one, or of a fault the scenario does not have.

        >>> sc = Scenario("s").with_overrides(radio_retention=10, background_rate=5)
        >>> sc.radio.retention, sc.background.rate
        (10.0, 5.0)
        >>> Scenario("s").with_overrides(vanish_rate=-1)
        Traceback (most recent call last):
        ...
        ValueError: vanish_rate must be a number in [0, 100] (per item per second), not -1
        """
        sc = self
        base_size = self.team.size
        if robots is not None:
            if robots < 1:
                raise ValueError(f"--robots must be >= 1, not {robots}")
            if sc.team.members is not None:
                raise ValueError(f"{sc.path}: the team is an explicit member list; "
                                 "--robots needs a team given by size and mix")
            sc = dataclasses.replace(sc, team=dataclasses.replace(sc.team, size=robots))
        if items is not None:
            if items < 0:
                raise ValueError(f"--items must be >= 0, not {items}")
            sc = dataclasses.replace(sc, items=dataclasses.replace(
                sc.items, count=items, positions=None))
        if seed is not None:
            sc = dataclasses.replace(sc, seed=seed)
        if focus is not None:
            sc = dataclasses.replace(sc, focus=dataclasses.replace(sc.focus, enabled=focus))
        if strength is not None:
            if not 0.0 <= strength <= 1.0:
                raise ValueError(f"--strength must be in [0, 1], not {strength}")
            sc = dataclasses.replace(sc, focus=dataclasses.replace(sc.focus, strength=strength))
        if time_limit is not None:
            if not time_limit > 0:
                raise ValueError(f"--time-limit must be > 0, not {time_limit}")
            sc = dataclasses.replace(sc, time_limit=float(time_limit))
        if compute_rate is not None:
            if not compute_rate > 0:
                raise ValueError(f"--compute-rate must be > 0, not {compute_rate}")
            sc = dataclasses.replace(sc, compute=dataclasses.replace(
                sc.compute, rate=float(compute_rate)))
        if compute_costs:
            # compute_costs.object=0.5 (each kind's cost, checked: a finite number >= 0)
            sc = dataclasses.replace(sc, compute=dataclasses.replace(
                sc.compute, costs=sc.compute.costs.replaced(compute_costs)))
        if compute_schedule is not None:
            if compute_schedule not in SCHEDULES:
                raise ValueError(f"compute_schedule must be one of {', '.join(SCHEDULES)}, "
                                 f"not {compute_schedule!r}")
            sc = dataclasses.replace(sc, compute=dataclasses.replace(
                sc.compute, schedule=compute_schedule))
        if ablation is not None or focus_exempt is not None:
            ab = sc.ablation
            sc = dataclasses.replace(sc, ablation=AblationSpec(
                ab.label if ablation is None else ablation,
                ab.focus_exempt if focus_exempt is None else tuple(sorted(focus_exempt))))
        if faults or (robots is not None and sc.faults):
            sc = sc._with_faults(_dotted(faults or {}))
        sc = sc._with_load(radio_retention, background_rate, relocate_rate, vanish_rate,
                           params)
        return sc._at_density(base_size) if scale_arena else sc

    def _at_density(self, base_size: int | None) -> Scenario:
        """This scenario's team in an arena scaled to the density of a team
        of ``base_size`` (see ``scale_arena`` in :meth:`with_overrides`).

        >>> sc = Scenario("s").with_overrides(robots=16, scale_arena=True)
        >>> sc.arena.width, sc.items.count, sc.radio.range
        (20.0, 40, 10.0)
        """
        n = self.team.size
        if base_size is None or n is None or n <= base_size:
            return self
        k = math.sqrt(n / base_size)
        arena = dataclasses.replace(self.arena, width=self.arena.width * k,
                                    height=self.arena.height * k)
        items = dataclasses.replace(self.items, count=round(self.items.count * n / base_size),
                                    positions=None)
        radio = dataclasses.replace(self.radio, range=SCALED_RADIO_RANGE)
        return dataclasses.replace(self, arena=arena, items=items, radio=radio)

    def _with_load(self, retention: float | None, background: float | None,
                   relocate: float | None, vanish: float | None,
                   params: Mapping[str, Any] | None) -> Scenario:
        """:meth:`with_overrides`' radio retention, message load, dynamic items
        and rule parameters."""
        sc = self
        if retention is not None:
            _bounded("radio_retention", retention, 0.0, RETENTION_MAX, "s", open_low=True)
            sc = dataclasses.replace(sc, radio=dataclasses.replace(
                sc.radio, retention=float(retention)))
        if background is not None:
            _bounded("background_rate", background, 0.0, BACKGROUND_RATE_MAX, "messages/s")
            sc = dataclasses.replace(sc, background=dataclasses.replace(
                sc.background, rate=float(background)))
        for name, value in (("relocate_rate", relocate), ("vanish_rate", vanish)):
            if value is not None:
                _bounded(name, value, 0.0, DYNAMIC_RATE_MAX, "per item per second")
                sc = dataclasses.replace(sc, dynamic_items=dataclasses.replace(
                    sc.dynamic_items, **{name: float(value)}))
        if params:
            from mapfocus.lang.ruleparams import check_param_value

            declared = sc.rule_params()
            merged = dict(sc.params)
            for name in sorted(params):
                if name not in declared:
                    hint = did_you_mean(name, declared)
                    known = ", ".join(sorted(declared)) or "none"
                    raise ValueError(f"params.{name}: no rule file of the team declares a "
                                     f"parameter '{name}' ({hint or 'declared: ' + known})")
                merged[name] = check_param_value(declared[name], params[name],
                                                 f"params.{name}")
            sc = dataclasses.replace(sc, params=tuple(sorted(merged.items())))
        return sc

    def rule_params(self) -> dict[str, Any]:
        """Every parameter the team's rule files declare
        (:class:`~mapfocus.lang.ruleparams.RuleParam`), by name."""
        if self.declared_params is not None:
            return dict(self.declared_params)
        out: dict[str, Any] = {}
        if not self.robot_types:  # a scenario made in code, with no team to run rules
            return out
        for path in sorted({self.rules_for(e.type) for e in self.robots()}):
            if os.path.isfile(path):
                out.update(load_rules(path).params)
        return out

    def override_types(self) -> dict[str, Any]:
        """Every fault parameter as a dotted override name, with its type
        (what ``--set``/``--vary`` type a value by: ``faults.NAME.PARAM``).

        >>> sc = Scenario("s", faults=(FaultSpec("cut", "partition", start=5.0, halves=True),))
        >>> types = sc.override_types()
        >>> types["faults.cut.for"], types["faults.cut.after.delay"]
        (<class 'float'>, <class 'float'>)
        """
        out: dict[str, Any] = {}
        for fault in self.faults:
            for param, kind in FAULT_PARAMETERS.items():
                out[f"faults.{fault.name}.{param}"] = kind
        for kind in WORK_KINDS:  # compute_costs.KIND: the units one item of it costs
            out[f"compute_costs.{kind}"] = float
        from mapfocus.lang.ruleparams import PYTHON_TYPES

        for name, decl in self.rule_params().items():
            out[f"params.{name}"] = PYTHON_TYPES[decl.kind]
        return out

    def _vocabulary(self) -> Vocabulary:
        """The behaviours and CB roles of the rule files the team runs."""
        defs = {k: d for path in sorted({self.rules_for(e.type) for e in self.robots()})
                for k, d in load_rules(path).behaviours.defs.items()}
        return Vocabulary(frozenset(defs), frozenset(r for d in defs.values() for r in d.roles))

    def _with_faults(self, overrides: Mapping[str, Any]) -> Scenario:
        """:meth:`with_overrides`' fault parameters, each fault checked against the team."""
        roster = {r.id: r.type for r in self.robots()}
        lacking = {name: [c for c in CAPABILITIES if getattr(t, c) is None]
                   for name, t in self.robot_types.items()}
        # A trigger's behaviour and role are checked against the rule files,
        # loaded only when an override names one.
        vocabulary = self._vocabulary() if any(
            k.endswith((".after.role", ".after.behaviour")) for k in overrides) else None
        faults = self.faults
        for key in sorted(overrides):
            faults = override_fault(faults, key, overrides[key], roster=roster,
                                    devices=lacking, vocabulary=vocabulary)
        for fault in faults:  # --robots may have left a named robot out
            named = [*(fault.robots or ()), *(fault.senders or ()), *(fault.receivers or ()),
                     *(r for g in fault.groups or () for r in g),
                     *([fault.trigger.robot] if fault.trigger and fault.trigger.robot else [])]
            missing = sorted(set(named) - set(roster))
            if missing:
                raise ValueError(f"fault '{fault.name}' names robot(s) {', '.join(missing)}, "
                                 f"not in the team of {len(roster)} robots")
            if fault.any is not None and fault.any > len(roster):
                raise ValueError(f"fault '{fault.name}' strikes any {fault.any} robots, but "
                                 f"the team has {len(roster)}")
        return dataclasses.replace(self, faults=faults)



#: The longest radio retention (s) a scenario may declare: longer than any run.
RETENTION_MAX = 1e6
#: The largest background message rate (messages per simulated second).
BACKGROUND_RATE_MAX = 10_000.0
#: The largest rate (per item per simulated second) of relocation or vanishing.
DYNAMIC_RATE_MAX = 100.0


def _bounded(name: str, value: float, low: float, high: float, unit: str, *,
             open_low: bool = False) -> None:
    """Refuse an override outside ``[low, high]`` (``(low, high]`` if ``open_low``)."""
    ok = (value > low if open_low else value >= low) and value <= high  # NaN fails
    if not ok or isinstance(value, bool):
        raise ValueError(f"{name} must be a number in {'(' if open_low else '['}{low:g}, "
                         f"{high:g}] ({unit}), not {value!r}")


def _dotted(faults: Mapping[str, Any]) -> dict[str, Any]:
    """Nested fault overrides as dotted names (``after``'s keys one level deeper).

    >>> _dotted({"cut": {"for": 30, "after": {"delay": 5}}})
    {'faults.cut.for': 30, 'faults.cut.after.delay': 5}
    """
    out: dict[str, Any] = {}
    for name, params in faults.items():
        if not isinstance(params, Mapping):
            raise ValueError(f"faults.{name}: expected parameters (faults.{name}.PARAM=VALUE)")
        for param, value in params.items():
            if param == "after" and isinstance(value, Mapping):
                out.update({f"faults.{name}.after.{k}": v for k, v in value.items()})
            else:
                out[f"faults.{name}.{param}"] = value
    return out


# -- the loader ---------------------------------------------------------------

#: Format versions of scenario files this release reads.
SCENARIO_VERSIONS = (1,)

_NAME_PATTERN = r"[A-Za-z_][A-Za-z0-9_-]*"
# Items are named i<k> by the simulator, the home area "home": robots may not be.
_RESERVED_ID = re.compile(r"home|i[0-9]+")


def _bounds_text(gt: float | None, ge: float | None, le: float | None) -> str:
    low = gt if gt is not None else ge
    if low is not None and le is not None:
        return f"in {'(' if gt is not None else '['}{low:g}, {le:g}]"
    if low is not None:
        return f"{'>' if gt is not None else '>='} {low:g}"
    return f"<= {le:g}" if le is not None else ""


def _number(*, gt: float | None = None, ge: float | None = None,
            le: float | None = None, code: str = "range") -> Custom[float]:
    """A finite number (an int is accepted as a float) with open or closed bounds:
    :class:`~mapfocus.lang.schema.Float` has closed ones only, and lets ``.inf`` through.
    A number out of bounds is reported with ``code``."""
    bounds = _bounds_text(gt, ge, le)

    def check(node: Node, sink: Diagnostics, key_path: str) -> float | Invalid:
        value = Float().check(node, sink, key_path)
        if value is INVALID:
            return INVALID
        if not math.isfinite(value):
            message = f"expected a finite number{' ' + bounds if bounds else ''}, got {value}"
        elif (gt is not None and value <= gt) or (ge is not None and value < ge) or (
                le is not None and value > le):
            shown = getattr(node, "value", value)
            message = f"expected a number {bounds}, got {shown}"
        else:
            return value
        sink.error(node.mark, code, message, key_path=key_path or None)
        return INVALID

    json: dict[str, Any] = {"type": "number"}
    if gt is not None:
        json["exclusiveMinimum"] = gt
    if ge is not None:
        json["minimum"] = ge
    if le is not None:
        json["maximum"] = le
    return Custom(check, name="float", json=json)


_A, _I, _RT, _T = ArenaSpec(), ItemsSpec(), RobotType(""), TeamSpec()
_G, _GR, _RG, _C = GpsSpec(), GripperSpec(), RangeSpec(), CameraSpec()
_RD, _TK, _FC, _SC = RadioSpec(), TaskSpec(), FocusSpec(), Scenario("")

_NAME = Str(pattern=_NAME_PATTERN)
_POINT = List(_number(), min_len=2, max_len=2)
_POSITIVE, _NON_NEGATIVE = _number(gt=0), _number(ge=0)
# A sensor's noise (sd, m): 1 km is already no measurement at all, and far
# larger ones (1e300) overflow the simulator's arithmetic into inf and NaN.
_NOISE = _number(ge=0, le=NOISE_MAX)
# Periods and delays (s) at most 1e6 (11.6 days, longer than any run): the
# runtimes count time in integer nanoseconds, and 1e300 s overflows them.
_PERIOD, _DELAY = _number(gt=0, le=1e6), _number(ge=0, le=1e6)
# An arena side (m) at most 10 km: larger ones overflow the layout's area
# arithmetic long before 1e308.
_SIDE = _number(gt=0, le=10_000)
# A body's radius (m) and mass (kg) at least 0.001: the physics refuses a
# body whose moment of inertia (m r^2 / 2) underflows to 0 (r = 1e-300).
_BODY = _number(ge=0.001)

_HOME = Map({
    "corner": Field(Str(enum=CORNERS), default=_A.home_corner,
                    doc="the arena corner the home area is in"),
    "size": Field(_POSITIVE, default=_A.home_size,
                  doc="side of the square home area (m), smaller than the arena"),
}, name="home area")
_ARENA = Map({
    "size": Field(List(_SIDE, min_len=2, max_len=2), default=[_A.width, _A.height],
                  doc="[width, height] of the walled arena (m); the origin is its "
                      "south-west corner"),
    "home": Field(_HOME, doc="the home area, a square in a corner"),
    "wall_thickness": Field(_POSITIVE, default=_A.wall_thickness, doc="m"),
}, name="arena")
_ITEMS = Map({
    "count": Field(Int(min=0), doc=f"how many items (default {_I.count}); with 'positions' "
                                   "it may be omitted, else it must be their number"),
    "radius": Field(_BODY, default=_I.radius, doc="m, at least 0.001"),
    "mass": Field(_BODY, default=_I.mass, doc="kg, at least 0.001"),
    "margin": Field(_NON_NEGATIVE, default=_I.margin,
                    doc="distance (m) from the walls of items scattered at random"),
    "positions": Field(List(_POINT), doc="[[x, y], ...] (m); omitted: scattered from the seed"),
}, name="items")
_MESSAGE_KIND = Str(pattern=_NAME_PATTERN)
_TASK = Map({
    "support_radius": Field(_POSITIVE, default=_TK.support_radius,
                            doc="a mate that declared support must stay this close (m) for "
                                "the item to move"),
    "supporters": Field(Int(min=1), default=_TK.supporters,
                        doc="how many mates that declared support must be that close for "
                            "the item to move"),
    "opened_by": Field(_MESSAGE_KIND, doc="the declared message (with 'call' and "
                                          "'concerns') by which the holder names a supporter; "
                                          "omitted: the message declared 'support: opens'"),
    "declared_by": Field(_MESSAGE_KIND, doc="the declared message (with 'call') the named "
                                            "supporter sends the holder to declare its support; "
                                            "omitted: the message declared 'support: declares'"),
    "ended_by": Field(List(_MESSAGE_KIND, min_len=1),
                      doc="declared messages (with 'call') that end a support, from the "
                          "supporter or from the holder to it; omitted: the messages declared "
                          "'support: ends'"),
}, name="task")
_FOCUS = Map({
    "enabled": Field(Bool(), default=_FC.enabled, doc="false: IsLocal always true"),
    "strength": Field(OneOf(Null, _number(ge=0, le=1)), default=_FC.strength,
                      doc="in [0, 1]; null: the rule set's"),
}, name="focus")
_COST_DOCS = {
    "condition": "one condition evaluated (the Selector's, a tree's, an action's expression)",
    "object": "one object examined by a quantifier or a selection, in reference order",
    "game_evaluation": "one (player, option) utility a game evaluates",
    "game_comparison": "one comparison of a game's algorithm (its sort and scan)",
    "message": "one message the World Modeler takes in",
    "focus_object": "one world-model object the Map Focuser evaluates, per pass (focus on)",
}


def _compute_number(code: str, *, what: str, null: bool) -> Custom[float | None]:
    """A finite number, > 0 for the rate (``null``: or none) and >= 0 for a
    cost, every mistake reported with ``code`` and what the value means."""
    positive = null  # the rate must be > 0; a cost may be 0 (free)
    bound = "> 0" if positive else ">= 0"

    def check(node: Node, sink: Diagnostics, key_path: str) -> float | Invalid | None:
        value = node.value if isinstance(node, ScalarNode) else node
        if null and value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int | float) or not (
                math.isfinite(value) and (value > 0 if positive else value >= 0)):
            number = isinstance(value, int | float) and not isinstance(value, bool)
            shown = f"{value:g}" if number else describe_node(node)
            sink.error(node.mark, code, f"{what} must be a finite number {bound}"
                       f"{' or null (free computation)' if null else ''}, got {shown}",
                       key_path=key_path or None)
            return INVALID
        return float(value)

    number: dict[str, Any] = {"type": "number",
                              **({"exclusiveMinimum": 0} if positive else {"minimum": 0})}
    json = {"anyOf": [{"type": "null"}, number]} if null else number
    return Custom(check, name="number", json=json)


_COMPUTE = Map({
    "rate": Field(_compute_number("compute-rate", what="the compute rate (work units per "
                                  "simulated second)", null=True), default=None,
                  doc="work units per simulated second of each robot's processor (shared by "
                      "the Focuser, messages, the tree and the Selector); null: free "
                      "computation"),
    "costs": Field(Map({
        kind: Field(_compute_number("compute-cost", what=f"compute cost '{kind}' (units per "
                                    "item)", null=False),
                    default=getattr(DEFAULT_COSTS, kind), doc=f"units per item: {doc}")
        for kind, doc in _COST_DOCS.items()}, name="costs"),
                   doc="work units per item of each kind of work (each 1 unless set)"),
    "schedule": Field(Str(enum=SCHEDULES), default="shared",
                      doc="under overload: 'shared' (background and the decision each get at "
                          "least half the capacity) or 'priority' (background first; the "
                          "decision may starve)"),
}, name="compute")
_ABLATION = Map({
    "label": Field(Str(), default="", doc="the variant's name in summaries and reports"),
    "focus_exempt": Field(List(Str()), default=[],
                          doc="object types focus never filters (one mechanism off)"),
}, name="ablation")
_RADIO = Map({
    "range": Field(OneOf(Null, _POSITIVE), default=_RD.range, doc="m; null: the whole arena"),
    "latency": Field(_DELAY, default=_RD.latency, doc="s"),
    "loss": Field(_number(ge=0, le=1), default=_RD.loss,
                  doc="probability that a delivery is lost"),
    "bandwidth": Field(OneOf(Null, _POSITIVE), default=_RD.bandwidth,
                       doc="messages per second sent per robot; null: unlimited"),
    "beacon": Field(Bool(), default=_RD.beacon,
                    doc="every message carries its sender's GPS fix"),
    "retention": Field(_number(gt=0, le=RETENTION_MAX, code="radio-retention"),
                       default=_RD.retention,
                       doc="s a received message stays in the world model (from when it was "
                           "sent), at most 1e6"),
}, name="radio")
_BG = BackgroundTrafficSpec()
_BACKGROUND = Map({
    "rate": Field(_number(ge=0, le=BACKGROUND_RATE_MAX, code="traffic-rate"), default=_BG.rate,
                  doc="broadcasts per simulated second from outside the team, in all "
                      "(Poisson arrivals); 0: none"),
    "kind": Field(_MESSAGE_KIND, default=_BG.kind,
                  doc="their message kind (the communication objects' 'kind'): one that no "
                      "rule file of the team declares, so no behaviour reads it"),
    "senders": Field(Int(min=1, max=10_000), default=_BG.senders,
                     doc="outside devices they come from (ids bg:<k>), each message from a "
                         "point drawn uniformly in the arena"),
}, name="background traffic")
_DYN = DynamicItemsSpec()
_DYNAMIC = Map({
    "relocate_rate": Field(_number(ge=0, le=DYNAMIC_RATE_MAX, code="dynamic-rate"),
                           default=_DYN.relocate_rate,
                           doc="per free item per simulated second: moved to a free place "
                               "drawn uniformly in the arena"),
    "vanish_rate": Field(_number(ge=0, le=DYNAMIC_RATE_MAX, code="dynamic-rate"),
                         default=_DYN.vanish_rate,
                         doc="per free item per simulated second: taken away for good"),
}, name="dynamic items")
_GPS = Map({
    "period": Field(_PERIOD, default=_G.period, doc="s"),
    "noise": Field(_NOISE, default=_G.noise, doc="Gaussian sd (m), at most 1000"),
}, name="gps")
_GRIPPER = Map({
    "reach": Field(_POSITIVE, default=_GR.reach,
                   doc="grasps an item whose centre is this close (m) to the robot's edge"),
}, name="gripper")
_RANGE = Map({
    # At most one a degree: each scanner casts a ray every period, so a ring
    # of 1e8 of them validated and then never finished its first scan.
    "count": Field(Int(min=1, max=360), default=_RG.count,
                   doc="scanners evenly on the perimeter, at most 360"),
    "range": Field(_POSITIVE, default=_RG.range, doc="m"),
    "period": Field(_PERIOD, default=_RG.period, doc="s"),
    "noise": Field(_NOISE, default=_RG.noise, doc="Gaussian sd (m), at most 1000"),
}, name="range scanners")
_CAMERA = Map({
    "fov": Field(_number(gt=0, le=360), default=DEFAULT_FOV_DEGREES,
                 doc="full field of view around the heading (degrees)"),
    "range": Field(_POSITIVE, default=_C.range, doc="m"),
    "period": Field(_PERIOD, default=_C.period, doc="s"),
    "latency": Field(_DELAY, default=_C.latency, doc="interpretation time (s)"),
    "forget": Field(List(Str()), default=list(_C.forget),
                    doc="object types of the rule set that the world model forgets when "
                        "the camera should see them and does not"),
}, name="camera")


def _or_none(schema: Map, device: str) -> Custom[dict[str, Any] | None]:
    """``schema``, or ``none`` (also ``null``): the robot type has no such device."""

    def check(node: Node, sink: Diagnostics, key_path: str) -> dict[str, Any] | Invalid | None:
        if isinstance(node, ScalarNode) and node.value in (None, "none"):
            return None
        if isinstance(node, ScalarNode):
            sink.error(node.mark, "type", f"expected a {device} mapping, or 'none' for a robot "
                       f"type without a {device}, got {describe_node(node)}",
                       key_path=key_path or None)
            return INVALID
        return schema.check(node, sink, key_path)

    return Custom(check, name=f"{device} or none", json={"oneOf": [
        {"const": "none"}, {"type": "null"}, schema.to_json_schema()]},
        doc=f"'none': no {device}")


_SENSORS = Map({"gps": Field(_GPS),
                "gripper": Field(_or_none(_GRIPPER, "gripper"),
                                 doc="'none': the type cannot catch items"),
                "range": Field(_RANGE),
                "camera": Field(_or_none(_CAMERA, "camera"),
                                doc="'none': the type sees nothing")}, name="sensors")
_CONTROL = Map({
    "decide": Field(OneOf(Null, _PERIOD), default=None,
                    doc="s between two decisions of the Selector; null: every physics step"),
    "tick": Field(OneOf(Null, _PERIOD), default=None,
                  doc="s between two ticks of the behaviour tree; null: every physics step"),
    "focus": Field(OneOf(Null, _PERIOD), default=None,
                   doc="s between two passes of the Map Focuser; null: 0.05"),
}, name="control", doc="how often the robot decides, ticks and refocuses: whole physics steps")
_ROBOT_TYPE = Map({
    "radius": Field(_BODY, default=_RT.radius, doc="m, at least 0.001"),
    "mass": Field(_BODY, default=_RT.mass, doc="kg, at least 0.001"),
    "max_speed": Field(_POSITIVE, default=_RT.max_speed, doc="m/s"),
    "avoidance": Field(_NON_NEGATIVE, default=_RT.avoidance,
                       doc="clearance (m) under which drives bend away from robots the range "
                           "scanners see; 0: no avoidance"),
    "rules": Field(Str(), doc="the rule file robots of this type run, relative to the "
                              "scenario file; omitted: the scenario's"),
    "sensors": Field(_SENSORS),
    "control": Field(_CONTROL),
}, name="robot type")
_MEMBER = Map({
    "id": Field(_NAME, required=True, doc="unique; not 'home' nor an item id (i<k>)"),
    "type": Field(Str(), required=True, doc="a key of robot_types"),
    "position": Field(_POINT, doc="[x, y] (m); omitted: drawn from the seed"),
    "heading": Field(_number(), doc="radians; omitted: drawn from the seed"),
}, name="team member")
_TEAM_FIELDS = {
    "size": Field(Int(min=1), default=_T.size, doc="robots r<k>, of type mix[k % len(mix)]"),
    "mix": Field(List(Str(), min_len=1), doc="robot types; omitted: every type, sorted"),
    "members": Field(List(_MEMBER, min_len=1), doc="an explicit list of robots"),
}
_TEAM_ANY = Map(_TEAM_FIELDS, name="team")
_TEAM_FORMS = OneOf(
    Map({k: _TEAM_FIELDS[k] for k in ("size", "mix")}, name="team by size and mix"),
    Map({"members": Field(_TEAM_FIELDS["members"].schema, required=True,
                          doc=_TEAM_FIELDS["members"].doc)}, name="team by members"),
)


def _check_team(node: Node, sink: Diagnostics, key_path: str) -> dict[str, Any] | Invalid:
    value = _TEAM_ANY.check(node, sink, key_path)
    if isinstance(node, MapNode) and "members" in node:
        for key in ("size", "mix"):
            key_node = node.key_node(key)
            if key_node is not None:
                sink.error(key_node.mark, "team-form", "a team is given either by 'size' and "
                           "'mix' or by 'members', not both", key_path=f"{key_path}.{key}",
                           hint=f"drop '{key}': with 'members' the team is that list")
                return INVALID
    return value


#: The shape of a scenario file (``version`` and ``kind`` are checked apart,
#: with the same messages as in rule files); also exported as JSON Schema.
SCENARIO_SCHEMA = Map({
    "version": Field(AnyValue, doc="format version"),
    "kind": Field(AnyValue),
    "name": Field(Str(), required=True, doc="the scenario's name, in summaries"),
    "rules": Field(Str(), required=True, doc="the rule file, relative to this file"),
    "seed": Field(Int(min=0), default=_SC.seed,
                  doc="seeds item scattering, start poses, noise and radio loss"),
    "time_limit": Field(_POSITIVE, default=_SC.time_limit, doc="simulated seconds"),
    # 1 ms at least: 50 times finer than the shipped step, and a run of a few
    # simulated minutes still takes minutes, not days.
    "dt": Field(_number(ge=0.001, le=0.2), default=_SC.dt, doc="physics time step (s)"),
    "arena": Field(_ARENA),
    "items": Field(_ITEMS),
    "task": Field(_TASK),
    "focus": Field(_FOCUS),
    "compute": Field(_COMPUTE),
    "ablation": Field(_ABLATION),
    "radio": Field(_RADIO),
    "robot_types": Field(MapOf(_ROBOT_TYPE, key=_NAME), required=True,
                         doc="robot type name -> body, drive, sensors, rule set"),
    "team": Field(Custom(_check_team, name="team", json=_TEAM_FORMS.to_json_schema()),
                  doc="either size and mix, or members"),
    "faults": Field(FAULTS_SCHEMA, doc="named faults: what goes wrong, when, to whom "
                                       "(stop, silence, blind, link, partition)"),
    "background_traffic": Field(_BACKGROUND, doc="broadcasts from outside the team that no "
                                                 "behaviour needs (the message load)"),
    "dynamic_items": Field(_DYNAMIC, doc="items that an outside process moves or takes away"),
    "params": Field(MapOf(AnyValue, key=_NAME),
                    doc="values of the parameters the rule files declare ('params:'), by name"),
}, name="mapfocus scenario file")


def _check_header(root: Node, sink: Diagnostics) -> bool:
    """``version`` and ``kind: scenario``; False if this is no scenario file at all."""
    if not isinstance(root, MapNode):
        sink.error(root.mark, "type", "a scenario file is a mapping with 'version' and "
                   "'kind: scenario'")
        return False
    kind_node, version_node = root.get("kind"), root.get("version")
    if kind_node is None:
        sink.error(root.mark, "missing-key", "missing required key 'kind'",
                   hint="add 'kind: scenario'", key_path="kind")
        return False
    kind = getattr(kind_node, "value", None)
    if not isinstance(kind_node, ScalarNode) or not isinstance(kind, str):
        sink.error(kind_node.mark, "type", f"expected a file kind (a string), got "
                   f"{describe_node(kind_node)}", hint="write 'kind: scenario'",
                   key_path="kind")
        return False
    if kind != "scenario":
        sink.error(kind_node.mark, "wrong-kind", f"expected a scenario file, got kind {kind!r}",
                   hint=did_you_mean(kind, ["scenario"])
                   or "load rule and behaviour files with mapfocus.lang.rules.load_rules",
                   key_path="kind")
        return False
    version = getattr(version_node, "value", None)
    known = ", ".join(map(str, SCENARIO_VERSIONS))
    if version_node is None:
        sink.error(root.mark, "missing-key", "missing required key 'version'",
                   hint="add 'version: 1'", key_path="version")
    elif not isinstance(version_node, ScalarNode) or type(version) is not int:
        sink.error(version_node.mark, "type", "expected the format version as an integer, "
                   f"got {describe_node(version_node)}", hint="write 'version: 1'",
                   key_path="version")
    elif version not in SCENARIO_VERSIONS:
        sink.error(version_node.mark, "unknown-version",
                   f"unknown scenario format version {version!r}",
                   hint=f"this release reads {known}", key_path="version")
    return True


def _node_at(root: Node, *steps: str | int) -> Node | None:
    node: Node | None = root
    for step in steps:
        if isinstance(step, int):
            node = node.items[step] if isinstance(node, SeqNode) and step < len(
                node.items) else None
        else:
            node = node.get(step) if isinstance(node, MapNode) else None
        if node is None:
            return None
    return node


def _mark_at(root: Node, *steps: str | int) -> Mark:
    """The mark of the deepest node along ``steps`` that the file has."""
    for depth in range(len(steps), -1, -1):
        node = _node_at(root, *steps[:depth])
        if node is not None:
            return node.mark
    return root.mark


def _path_text(*steps: str | int) -> str:
    out = ""
    for step in steps:
        out += f"[{step}]" if isinstance(step, int) else (f".{step}" if out else step)
    return out


def _get(value: Any, *keys: str) -> Any:
    """``value[k1][k2]...``; INVALID if a step is missing or failed."""
    for key in keys:
        if not isinstance(value, dict) or key not in value or value[key] is INVALID:
            return INVALID
        value = value[key]
    return value


_Box = tuple[float, float, float, float]


class _Checker:
    """The checks that need the whole document, on the values that validated."""

    def __init__(self, root: MapNode, path: str, value: dict[str, Any], sink: Diagnostics,
                 plugins: Plugins) -> None:
        self.root, self.path, self.v, self.sink = root, path, value, sink
        self.plugins = plugins
        self.rule_sets: dict[str, RuleSet | None] = {}
        self.no_selector: set[tuple[str | int, ...]] = set()

    def error(self, steps: tuple[str | int, ...], code: str, message: str,
              hint: str | None = None) -> None:
        self.sink.error(_mark_at(self.root, *steps), code, message, hint=hint,
                        key_path=_path_text(*steps))

    def run(self) -> None:
        arena = self.arena()
        if arena is not None:
            self.items(*arena)
        types = _get(self.v, "robot_types")
        if isinstance(types, dict):
            if not types:
                self.error(("robot_types",), "no-robot-types",
                           "a scenario declares at least one robot type")
            self.team({k: t for k, t in types.items() if t is not INVALID}, set(types),
                      arena[:2] if arena is not None else None)
        self.rules()
        self.carry_rule()
        self.control_periods()
        self.sensor_periods()
        self.faults()
        self.background_kind()
        self.rule_params()

    def background_kind(self) -> None:
        """``background_traffic.kind`` is no message a rule file of the team
        declares: background messages carry no fields and are meant to be
        what no behaviour needs, so one that posed as the team's own (a
        ``help_call`` without its call or position) would be misread."""
        traffic = self.v.get("background_traffic")
        kind = _get(traffic, "kind") if isinstance(traffic, dict) and "kind" in traffic \
            else _BG.kind
        if not isinstance(traffic, dict) or not isinstance(kind, str) or not self.rule_sets \
                or None in self.rule_sets.values():
            return
        declared = {k for rules in self.rule_sets.values() if rules is not None
                    for k in rules.types.message_types}
        if kind in declared:
            self.error(("background_traffic", "kind"), "traffic-kind",
                       f"background_traffic.kind is '{kind}', a message the team's rule files "
                       "declare: background traffic is what no behaviour needs, and its "
                       "messages carry no fields",
                       hint=f"use a kind no rule file declares, e.g. '{_BG.kind}'")

    def rule_params(self) -> None:
        """Each ``params:`` value names a parameter a rule file of the team
        declares, and is of its kind."""
        from mapfocus.lang.ruleparams import check_param_value

        given = self.v.get("params")
        if not isinstance(given, dict) or not self.rule_sets or None in self.rule_sets.values():
            return
        declared = {k: p for rules in self.rule_sets.values() if rules is not None
                    for k, p in rules.params.items()}
        typed: dict[str, Any] = {}
        self.v["params"] = typed  # the values as their declarations type them (_build)
        for name, value in given.items():
            if value is INVALID:
                continue
            decl = declared.get(name)
            if decl is None:
                known = ", ".join(sorted(declared))
                self.error(("params", name), "unknown-param",
                           f"no rule file of the team declares a parameter '{name}'",
                           hint=did_you_mean(name, declared) or (
                               f"declared: {known}" if known else
                               "declare it under 'params:' in a rule file"))
                continue
            try:
                typed[name] = check_param_value(decl, value, f"params.{name}")
            except ValueError as exc:
                node = _node_at(self.root, "params", name)
                self.sink.error(node.mark if node is not None else self.root.mark,
                                "param-type", str(exc), key_path=f"params.{name}",
                                hint=f"declared at {decl.mark}" if decl.mark else None)

    def faults(self) -> None:
        """Each fault against the team, its robot types' devices and its rule files."""
        faults = self.v.get("faults")
        team, types = self.v.get("team", {}), _get(self.v, "robot_types")
        if not isinstance(faults, dict) or not isinstance(types, dict) or (
                not isinstance(team, dict)):
            return
        roster = _roster(team, types)
        if roster is None:
            return
        lacking = {name: [c for c in CAPABILITIES if isinstance(t, dict) and isinstance(
                              t.get("sensors", {}), dict) and t.get("sensors", {}).get(
                              c, {}) is None] for name, t in types.items()}
        vocabulary = None
        if self.rule_sets and None not in self.rule_sets.values():
            defs = {k: d for rules in self.rule_sets.values() if rules is not None
                    for k, d in rules.behaviours.defs.items()}
            vocabulary = Vocabulary(frozenset(defs), frozenset(
                role for d in defs.values() for role in d.roles))

        def error(steps: tuple[str | int, ...], code: str, message: str,
                  hint: str | None) -> None:
            self.error(("faults", *steps), code, message, hint=hint)

        check_faults({k: f for k, f in faults.items() if f is not INVALID}, error,
                     roster=roster, devices=lacking, vocabulary=vocabulary)

    def sensor_periods(self) -> None:
        """Each sensor's period is at least one physics step: a sensor reads a
        world that changes once per step, and a shorter period only schedules
        more reads of the same world (1e-9 s: a billion a second, which hangs
        the run; below 0.5 ns, a period the runtimes' clocks cannot hold)."""
        dt = self.v.get("dt", _SC.dt)
        types = _get(self.v, "robot_types")
        if not isinstance(dt, float | int) or not isinstance(types, dict):
            return
        for name, t in types.items():
            sensors = t.get("sensors") if isinstance(t, dict) else None
            for device in ("gps", "range", "camera") if isinstance(sensors, dict) else ():
                period = _get(sensors, device, "period")
                if isinstance(period, float | int) and not isinstance(period, bool) and (
                        period < dt * (1 - 1e-9)):
                    self.error(("robot_types", name, "sensors", device, "period"),
                               "sensor-period",
                               f"sensors.{device}.period is {period:g} s, shorter than a "
                               f"physics step (dt = {dt:g} s): a sensor reads the world at "
                               "most once per step",
                               hint=f"make it at least {dt:g} s, or make dt smaller")

    def control_periods(self) -> None:
        """Each robot type's control periods are whole numbers of physics steps."""
        dt = self.v.get("dt", _SC.dt)
        types = _get(self.v, "robot_types")
        if not isinstance(dt, float | int) or not isinstance(types, dict):
            return
        for name, t in types.items():
            control = t.get("control") if isinstance(t, dict) else None
            if not isinstance(control, dict):
                continue
            for key, period in control.items():
                if not isinstance(period, float | int) or isinstance(period, bool):
                    continue
                steps = period / dt
                if steps < 1 - 1e-9 or abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
                    self.error(("robot_types", name, "control", key), "control-period",
                               f"control.{key} is {period:g} s, but a robot acts between "
                               f"physics steps (dt = {dt:g} s): it must be a whole number of "
                               "them, at least one",
                               hint=f"e.g. {dt:g}, {2 * dt:g} or {4 * dt:g}")

    # -- arena and items ------------------------------------------------------

    def arena(self) -> tuple[float, float, _Box | None] | None:
        """Width, height and the home square (x0, y0, x1, y1) of what validated."""
        arena = self.v.get("arena", {})
        size = _get(arena, "size") if "size" in arena else [_A.width, _A.height]
        if size is INVALID or INVALID in size:
            return None
        width, height = size
        home = arena.get("home", {})
        if home is INVALID:
            return width, height, None
        corner, side = home.get("corner", _A.home_corner), home.get("size", _A.home_size)
        if side is not INVALID and side >= min(width, height):
            self.error(("arena", "home", "size"), "home-too-large",
                       f"the home area ({side:g} m square) must be smaller than the arena "
                       f"({width:g} x {height:g} m)")
            return width, height, None
        if corner is INVALID or side is INVALID:
            return width, height, None
        x0 = 0.0 if corner in ("sw", "nw") else width - side
        y0 = 0.0 if corner in ("sw", "se") else height - side
        return width, height, (x0, y0, x0 + side, y0 + side)

    def items(self, width: float, height: float, home: _Box | None) -> None:
        items = self.v.get("items", {})
        if items is INVALID:
            return
        radius = items.get("radius", _I.radius)
        positions, count = items.get("positions"), items.get("count")
        if positions is not None and positions is not INVALID and isinstance(count, int) and (
                count != len(positions)):
            self.error(("items", "count"), "items-count",
                       f"items.count is {count} but {len(positions)} positions are given",
                       hint="omit 'count' when the positions are listed")
        if radius is INVALID:
            return
        if isinstance(positions, list):
            for k, point in enumerate(positions):
                if point is INVALID or INVALID in point:
                    continue
                steps: tuple[str | int, ...] = ("items", "positions", k)
                x, y = point
                if not (radius <= x <= width - radius and radius <= y <= height - radius):
                    self.error(steps, "outside-arena",
                               f"item i{k} at ({x:g}, {y:g}) is not inside the "
                               f"{width:g} x {height:g} m arena (item radius {radius:g} m)")
                elif home is not None and home[0] <= x <= home[2] and home[1] <= y <= home[3]:
                    self.error(steps, "item-in-home",
                               f"item i{k} at ({x:g}, {y:g}) starts inside the home area")
        elif positions is None and count is not INVALID and home is not None and (
                items.get("margin") is not INVALID):
            self.scatter(width, height, home, count if count is not None else _I.count,
                         radius, items.get("margin", _I.margin))

    def scatter(self, width: float, height: float, home: _Box,
                count: int, radius: float, margin: float) -> None:
        """Items scattered at random must fit: their squares (side 2r) may cover at most
        half the free area (centres ``margin + radius`` from the walls, outside home)."""
        if count == 0:
            return
        inset = margin + radius
        x0, y0, x1, y1 = inset, inset, width - inset, height - inset
        if x1 <= x0 or y1 <= y0:
            self.error(("items", "margin"), "items-do-not-fit",
                       f"no room for items: a margin of {margin:g} m and a radius of "
                       f"{radius:g} m leave no free area in the {width:g} x {height:g} m arena")
            return
        hx0, hy0, hx1, hy1 = (home[0] - radius, home[1] - radius, home[2] + radius,
                              home[3] + radius)
        overlap = max(0.0, min(x1, hx1) - max(x0, hx0)) * max(0.0, min(y1, hy1) - max(y0, hy0))
        free = (x1 - x0) * (y1 - y0) - overlap
        square = (2 * radius) ** 2  # 0.0 for a radius of 1e-300
        most = math.inf if square == 0 else free / 2 / square
        if count > most:
            self.error(("items", "count"), "items-do-not-fit",
                       f"{count} items of radius {radius:g} m do not fit in the free "
                       f"{free:.3g} m^2 of the arena (at most {int(most)})",
                       hint="scattered items may cover at most half the free area")

    # -- team -----------------------------------------------------------------

    def unknown_type(self, name: Any, declared: set[str], steps: tuple[str | int, ...]) -> bool:
        if not isinstance(name, str) or name in declared:
            return False
        hint = did_you_mean(name, declared) or (
            "declared: " + ", ".join(sorted(declared)) if declared else None)
        self.error(steps, "unknown-robot-type", f"unknown robot type '{name}'", hint=hint)
        return True

    def team(self, types: dict[str, Any], declared: set[str],
             arena: tuple[float, float] | None) -> None:
        team = self.v.get("team", {})
        if team is INVALID:
            return
        mix = team.get("mix")
        if isinstance(mix, list):
            for i, name in enumerate(mix):
                self.unknown_type(name, declared, ("team", "mix", i))
        members = team.get("members")
        if not isinstance(members, list):
            return
        first: dict[str, int] = {}
        placed: list[tuple[int, float, float, float]] = []
        for i, member in enumerate(members):
            if member is INVALID:
                continue
            rid, rtype, pos = member.get("id"), member.get("type"), member.get("position")
            if isinstance(rid, str):
                self.member_id(rid, i, first)
            if self.unknown_type(rtype, declared, ("team", "members", i, "type")):
                continue
            radius = _get(types, rtype, "radius") if isinstance(rtype, str) else INVALID
            if arena is None or radius is INVALID or not isinstance(pos, list) or (
                    INVALID in pos):
                continue
            x, y = pos
            width, height = arena
            steps: tuple[str | int, ...] = ("team", "members", i, "position")
            if not (radius <= x <= width - radius and radius <= y <= height - radius):
                self.error(steps, "outside-arena",
                           f"robot '{rid}' at ({x:g}, {y:g}) is not inside the {width:g} x "
                           f"{height:g} m arena (robot radius {radius:g} m)")
                continue
            for j, ox, oy, other_radius in placed:
                if math.hypot(x - ox, y - oy) < radius + other_radius:
                    self.error(steps, "robots-overlap",
                               f"robot '{rid}' at ({x:g}, {y:g}) overlaps robot "
                               f"'{members[j]['id']}' (team.members[{j}])")
                    break
            placed.append((i, x, y, radius))

    def member_id(self, rid: str, i: int, first: dict[str, int]) -> None:
        steps = ("team", "members", i, "id")
        if rid in first:
            line = _mark_at(self.root, "team", "members", first[rid], "id").line
            self.error(steps, "duplicate-robot-id",
                       f"robot id '{rid}' is already used on line {line}")
        else:
            first[rid] = i
        if _RESERVED_ID.fullmatch(rid):
            what = "the home area" if rid == "home" else "an item (items are named i<k>)"
            self.error(steps, "reserved-robot-id", f"robot id '{rid}' is the id of {what}")

    # -- rule files -----------------------------------------------------------

    def rules(self) -> None:
        top = self.rule_file(("rules",), self.v.get("rules"))
        exempt = _get(self.v, "ablation", "focus_exempt")
        if top is not None and isinstance(exempt, list):
            known = top.types.object_types
            for i, tname in enumerate(exempt):
                if isinstance(tname, str) and tname not in known:
                    self.error(("ablation", "focus_exempt", i), "unknown-type",
                               f"unknown object type '{tname}'", hint=did_you_mean(tname, known))
        types = _get(self.v, "robot_types")
        if not isinstance(types, dict):
            return
        for name, rtype in types.items():
            if rtype is INVALID:
                continue
            steps = ("robot_types", name, "rules")
            rules = self.rule_file(steps, rtype["rules"]) if "rules" in rtype else top
            if rules is not None:
                self.selector(steps if "rules" in rtype else ("rules",),
                              rtype.get("rules", self.v.get("rules")), rules)
                self.capabilities(name, rtype, rules)
            forget = _get(rtype, "sensors", "camera", "forget")
            if rules is None or not isinstance(forget, list):
                continue  # a rule file that failed is reported in that file
            known = rules.types.object_types
            for i, tname in enumerate(forget):
                if isinstance(tname, str) and tname not in known:
                    self.error(("robot_types", name, "sensors", "camera", "forget", i),
                               "unknown-type", f"unknown object type '{tname}'",
                               hint=did_you_mean(tname, known))

    def selector(self, steps: tuple[str | int, ...], name: Any, rules: RuleSet) -> None:
        """A rule file a robot runs has a Selector: it is what decides (the
        compiler has nothing to compile without one). Reported at the key
        naming the file, once however many robot types run it."""
        if rules.selector is None and steps not in self.no_selector:
            self.no_selector.add(steps)
            self.error(steps, "rules-no-selector",
                       f"{name} has no 'selector:' section, but a robot runs the "
                       "Selector of its rule file",
                       hint="name a rule file with a selector (such as one that imports "
                            "this one), or add a 'selector:' section to it")

    def capabilities(self, name: str, rtype: dict[str, Any], rules: RuleSet) -> None:
        """Every behaviour the type's rules can run, against the type's devices.

        The behaviours the Selector runs, and those they use in turn, down to
        their actions: actions whose manifests ``requires`` a device the type
        declares ``none`` are an error (``missing-capability``), one per
        device, at its ``none``, naming each such action with the behaviour
        the Selector runs and the one that uses the action.
        """
        sensors = rtype.get("sensors", {})
        lacking = [c for c in CAPABILITIES if isinstance(sensors, dict) and c in sensors
                   and sensors[c] is None]
        if not lacking or rules.selector is None:
            return
        defs = rules.behaviours.defs
        uses: dict[str, dict[str, str]] = {device: {} for device in lacking}  # action -> where
        for top in sorted({r.run for s in rules.selector.states.values() for r in s.rules}):
            for user, action in _actions_of(top, defs, self.plugins):
                manifest = self.plugins.actions.find(action)
                for device in lacking:
                    if manifest is not None and device in manifest.requires:
                        via = "" if user == top else f", through '{user}'"
                        uses[device].setdefault(action, f"behaviour '{top}'{via}")
        for device, actions in uses.items():
            if not actions:
                continue
            listed = "; ".join(f"'{a}' (in {w})" for a, w in sorted(actions.items()))
            self.error(("robot_types", name, "sensors", device), "missing-capability",
                       f"robot type '{name}' has no {device}, but its rules run actions that "
                       f"need one: {listed}",
                       hint=f"give '{name}' a {device}, or let it run rules whose behaviours "
                            f"need no {device}")

    # -- the carry rule -------------------------------------------------------

    #: The fields the carry rule reads off each of its messages.
    _CARRY_FIELDS = {"opened_by": ("call", "concerns"), "declared_by": ("call",),
                     "ended_by": ("call",)}

    #: The ``support:`` step of a message declaration that fills in each key left out.
    _CARRY_STEPS = {"opened_by": "opens", "declared_by": "declares", "ended_by": "ends"}

    def carry_rule(self) -> None:
        """The messages ``task:`` names are declared, with the fields it reads;
        a key left out is filled in from the declarations' ``support:``.

        Declared in any rule file the team runs (the scenario's and its robot
        types'); when one of them failed to load, its errors stand alone.
        """
        task = self.v.get("task", {})
        if not isinstance(task, dict) or not self.rule_sets or None in self.rule_sets.values():
            return
        declared = {kind: mtype for rules in self.rule_sets.values() if rules is not None
                    for kind, mtype in rules.types.message_types.items()}
        self._carry_defaults(task, declared)
        for key, needs in self._CARRY_FIELDS.items():
            value = task.get(key)
            if value is None or value is INVALID:
                continue
            named = [(k, n) for k, n in enumerate(value)] if isinstance(value, list) else [
                (None, value)]
            for index, kind in named:
                steps: tuple[str | int, ...] = ("task", key) if index is None else (
                    "task", key, index)
                if not isinstance(kind, str):
                    continue
                mtype = declared.get(kind)
                if mtype is None:
                    self.error(steps, "unknown-message",
                               f"task.{key} names message '{kind}', which no rule file of "
                               "the team declares",
                               hint=did_you_mean(kind, declared) or (
                                   "declared: " + ", ".join(sorted(declared)) if declared
                                   else "declare it under 'messages:' in a rule file"))
                    continue
                missing = [f for f in needs if f not in mtype.fields]
                if missing:
                    self.error(steps, "carry-message-fields",
                               f"task.{key} names message '{kind}', which has no field "
                               + " and no field ".join(f"'{f}'" for f in missing)
                               + ": the carry rule reads " + ", ".join(needs) + " off it",
                               hint=f"add {', '.join(missing)} to the fields of '{kind}', "
                                    "or name another message")

    def _carry_defaults(self, task: dict[str, Any], declared: dict[str, Any]) -> None:
        """Fill in the carry rule's kinds the scenario left out, from ``support:``."""
        filled: dict[str, Any] = {}
        for key, step in self._CARRY_STEPS.items():
            if key in task:
                continue
            kinds = sorted(k for k, m in declared.items() if m.support == step)
            if key == "ended_by":
                if kinds:
                    filled[key] = kinds
            elif len(kinds) == 1:
                filled[key] = kinds[0]
            elif len(kinds) > 1:
                self.error(("task",), "carry-rule-ambiguous",
                           f"messages {', '.join(kinds)} all say 'support: {step}': the carry "
                           f"rule takes one", hint=f"name it: 'task: {{{key}: {kinds[0]}}}'")
        if filled:
            self.v["task"] = {**task, **filled}

    def rule_file(self, steps: tuple[str | int, ...], name: Any) -> RuleSet | None:
        if not isinstance(name, str):
            return None
        target = resolve_path(self.path, name)
        if not os.path.isfile(target):
            self.error(steps, "rules-missing", f"rule file not found: {name}")
            return None
        if target not in self.rule_sets:
            self.rule_sets[target] = check_rules(target, self.sink, plugins=self.plugins)
            rules = self.rule_sets[target]
            if rules is not None and rules.kind != "rules":
                self.error(steps, "rules-kind", f"{name} is a {rules.kind} file; a scenario "
                           "runs a rule file (kind: rules)")
                self.rule_sets[target] = None
        return self.rule_sets[target]


def _roster(team: dict[str, Any], types: dict[str, Any]) -> dict[str, str] | None:
    """Robot id -> type of the team that validated (None if it did not)."""
    members = team.get("members")
    if isinstance(members, list):
        if any(not isinstance(m, dict) or not isinstance(m.get("id"), str) for m in members):
            return None
        return {m["id"]: str(m.get("type")) for m in members}
    mix, size = team.get("mix") or sorted(types), team.get("size", _T.size)
    if mix is INVALID or INVALID in mix or not isinstance(size, int):
        return None
    spec = Scenario("", team=TeamSpec(size=size, mix=tuple(mix)))
    return {r.id: r.type for r in spec.robots()}


def _actions_of(name: str, defs: Mapping[str, Any],
                plugins: Plugins) -> list[tuple[str, str]]:
    """The actions behaviour ``name`` can run, each with the behaviour that
    names it (an LLB's action, or an action written inline in a tree), in the
    order first met; behaviours used more than once are visited once."""
    out: list[tuple[str, str]] = []
    seen: set[str] = set()

    def visit(behaviour: str) -> None:
        if behaviour in seen or behaviour not in defs:
            return
        seen.add(behaviour)
        d = defs[behaviour]
        if d.action is not None:
            out.append((behaviour, d.action))
        for used in d.uses():
            if used in defs:
                visit(used)
            elif plugins.actions.find(used) is not None:
                out.append((behaviour, used))

    visit(name)
    return out


def resolve_path(scenario_path: str, name: str) -> str:
    """A path written in a scenario file, relative to that file (normalised,
    not made absolute, so that diagnostics keep the user's relative paths).

    >>> resolve_path("scenarios/foraging.yaml", "../rules/foraging.yaml")
    'rules/foraging.yaml'
    """
    return os.path.normpath(os.path.join(os.path.dirname(scenario_path), name))


def _build(path: str, v: dict[str, Any]) -> Scenario:
    arena = v.get("arena", {})
    width, height = arena.get("size", (_A.width, _A.height))
    home = arena.get("home", {})
    items = v.get("items", {})
    positions = items.get("positions")
    points = None if positions is None else tuple((float(x), float(y)) for x, y in positions)
    types: dict[str, RobotType] = {}
    for name in sorted(v["robot_types"]):
        t = v["robot_types"][name]
        sensors = t.get("sensors", {})
        camera_v, gripper_v = sensors.get("camera", {}), sensors.get("gripper", {})
        camera = dict(camera_v or {})
        if "forget" in camera:
            camera["forget"] = tuple(camera["forget"])
        if "fov" in camera:  # files say degrees; the library works in radians
            camera["fov"] = math.radians(camera["fov"])
        types[name] = RobotType(
            name, radius=t["radius"], mass=t["mass"], max_speed=t["max_speed"],
            avoidance=t["avoidance"],
            rules=os.path.abspath(resolve_path(path, t["rules"])) if "rules" in t else None,
            gps=GpsSpec(**sensors.get("gps", {})),
            gripper=None if gripper_v is None else GripperSpec(**gripper_v),
            range=RangeSpec(**sensors.get("range", {})),
            camera=None if camera_v is None else CameraSpec(**camera),
            control=ControlSpec(**t.get("control", {})))
    team_v = v.get("team", {})
    if team_v.get("members") is not None:
        members = tuple(RobotEntry(m["id"], m["type"],
                                   None if "position" not in m else (
                                       float(m["position"][0]), float(m["position"][1])),
                                   m.get("heading")) for m in team_v["members"])
        team = TeamSpec(size=len(members), mix=(), members=members)
    else:
        mix = tuple(team_v.get("mix") or sorted(types))
        team = TeamSpec(size=team_v.get("size", _T.size), mix=mix)
    return Scenario(
        name=v["name"], path=path, rules=os.path.abspath(resolve_path(path, v["rules"])),
        seed=v["seed"], time_limit=v["time_limit"], dt=v["dt"],
        arena=ArenaSpec(width=width, height=height,
                        home_corner=home.get("corner", _A.home_corner),
                        home_size=home.get("size", _A.home_size),
                        wall_thickness=arena.get("wall_thickness", _A.wall_thickness)),
        items=ItemsSpec(count=items.get("count", len(points) if points is not None
                                        else _I.count),
                        radius=items.get("radius", _I.radius), mass=items.get("mass", _I.mass),
                        margin=items.get("margin", _I.margin), positions=points),
        robot_types=types, team=team,
        radio=RadioSpec(**v.get("radio", {})), task=_task(v.get("task", {})),
        focus=FocusSpec(**v.get("focus", {})),
        compute=ComputeSpec(v.get("compute", {}).get("rate"), ComputeCosts.from_mapping(
            v.get("compute", {}).get("costs", {})), v.get("compute", {}).get(
            "schedule", "shared")),
        ablation=AblationSpec(v.get("ablation", {}).get("label", ""), tuple(sorted(
            v.get("ablation", {}).get("focus_exempt", [])))),
        faults=build_faults(v.get("faults", {})),
        background=BackgroundTrafficSpec(**v.get("background_traffic", {})),
        dynamic_items=DynamicItemsSpec(**v.get("dynamic_items", {})),
        params=tuple(sorted(v.get("params", {}).items())),
    )



def _task(v: dict[str, Any]) -> TaskSpec:
    ended = v.get("ended_by")
    return TaskSpec(**{**v, "ended_by": None if ended is None else tuple(ended)})


def check_scenario(path: str | os.PathLike[str], sink: Diagnostics, *,
                   text: str | bytes | None = None, plugins: Plugins | None = None,
                   registry: MetricRegistry | None = None,
                   actions: ActionRegistry | None = None) -> Scenario | None:
    """Load and check a scenario file; None (diagnostics in ``sink``) if invalid.

    Every problem is recorded at once: the YAML, the shape (with did-you-mean
    hints for unknown keys), then the checks that need the whole document
    (robot types the team names, ids, positions inside the arena, whether the
    items fit) and the rule files it names, which are checked in turn; their
    own errors are reported in those files, as a rule file's imports are.
    ``plugins`` is what the rule files may name (see
    :func:`~mapfocus.lang.rules.check_rules`; ``registry=`` and ``actions=``
    are deprecated).

    >>> sink = Diagnostics()
    >>> check_scenario("s.yaml", sink, text="version: 1\\nkind: scenario\\nname: x\\n"
    ...                "rules: r.yaml\\nrobot_types: {bot: {radius: 0}}\\nteam: {mix: [bto]}\\n")
    >>> for d in sink.items:
    ...     print(d.format())  # doctest: +NORMALIZE_WHITESPACE
    s.yaml:5:29: error[range]: expected a number >= 0.001, got 0 (at robot_types.bot.radius)
    s.yaml:6:14: error[unknown-robot-type]: unknown robot type 'bto' (at team.mix[0]);
        did you mean 'bot'?
    s.yaml:4:8: error[rules-missing]: rule file not found: r.yaml (at rules)
    """
    path = os.fspath(path)
    first, dropped = len(sink.items), sink.dropped
    # keep_whole: an ambiguous boolean is reported beside the file's other errors.
    root = load_yaml(path, text=text, diagnostics=sink, keep_whole=True)
    if root is None or not _check_header(root, sink):
        return None
    assert isinstance(root, MapNode)
    value = SCENARIO_SCHEMA.check(root, sink, "")
    if value is INVALID:  # pragma: no cover - the header check saw a mapping
        return None
    chosen = bundle(plugins, caller="check_scenario", registry=registry, actions=actions)
    checker = _Checker(root, path, value, sink, chosen)
    checker.run()
    if sink.dropped > dropped or any(d.severity == "error" for d in sink.items[first:]):
        return None
    declared = {k: p for rules in checker.rule_sets.values() if rules is not None
                for k, p in rules.params.items()}
    return dataclasses.replace(_build(path, value), declared_params=declared)


def load_scenario(path: str | os.PathLike[str], *, plugins: Plugins | None = None,
                  registry: MetricRegistry | None = None,
                  actions: ActionRegistry | None = None) -> Scenario:
    """Load a scenario file, raising :class:`~mapfocus.errors.ConfigError` (with
    every diagnostic, those of the rule files it names included) if invalid.

    >>> sc = load_scenario("scenarios/foraging.yaml")
    >>> sc.name, len(sc.robots()), os.path.relpath(sc.rules)
    ('foraging', 4, 'rules/foraging.yaml')
    """
    sink = Diagnostics()
    chosen = bundle(plugins, caller="load_scenario", registry=registry, actions=actions)
    scenario = check_scenario(path, sink, plugins=chosen)
    if scenario is None or sink.has_errors:
        raise ConfigError(sink.sorted() or [
            Diagnostic(Mark(os.fspath(path)), "invalid", "invalid scenario file")])
    return scenario


def load_scenario_text(text: str, name: str = "<scenario>", *,
                       plugins: Plugins | None = None,
                       registry: MetricRegistry | None = None,
                       actions: ActionRegistry | None = None) -> Scenario:
    """Like :func:`load_scenario`, from a string (``rules`` paths resolve from the
    directory part of ``name``, so from the cwd by default)."""
    sink = Diagnostics()
    chosen = bundle(plugins, caller="load_scenario_text", registry=registry, actions=actions)
    scenario = check_scenario(name, sink, text=text, plugins=chosen)
    if scenario is None or sink.has_errors:
        raise ConfigError(sink.sorted() or [Diagnostic(Mark(name), "invalid",
                                                       "invalid scenario file")])
    return scenario
