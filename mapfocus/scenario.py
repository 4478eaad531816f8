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
from dataclasses import dataclass, field
from typing import Literal

Corner = Literal["sw", "se", "nw", "ne"]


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


@dataclass(frozen=True)
class CameraSpec:
    """Camera and frame grabber: recognises items, the home area and robots
    within ``range`` m and ``fov`` degrees (full angle around the heading);
    interpreting a frame takes ``latency`` s (in parallel with the other sensors)."""

    period: float = 0.2
    latency: float = 0.2
    range: float = 3.0
    fov: float = 120.0
    forget: tuple[str, ...] = ("item",)


@dataclass(frozen=True)
class RadioSpec:
    """Communication device: broadcast and unicast within ``range`` m (None:
    the whole arena), delivered after ``latency`` s, each delivery lost with
    probability ``loss``; at most ``bandwidth`` messages per second sent per
    robot (None: unlimited; the excess waits in the device's queue)."""

    range: float | None = None
    latency: float = 0.05
    loss: float = 0.0
    bandwidth: float | None = None


@dataclass(frozen=True)
class RobotType:
    """One kind of robot: body, drive, sensors and the rule set it runs
    (``rules`` None: the scenario's)."""

    name: str
    radius: float = 0.15
    mass: float = 5.0
    max_speed: float = 0.5
    rules: str | None = None
    gps: GpsSpec = field(default_factory=GpsSpec)
    gripper: GripperSpec = field(default_factory=GripperSpec)
    range: RangeSpec = field(default_factory=RangeSpec)
    camera: CameraSpec = field(default_factory=CameraSpec)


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
    """The task rule the simulation enforces: an item moves only while a mate
    that declared support by message is within ``support_radius`` m of it."""

    support_radius: float = 1.0


@dataclass(frozen=True)
class FocusSpec:
    """Focus on or off (off: IsLocal always true) and its strength in [0, 1]
    (None: the rule set's)."""

    enabled: bool = True
    strength: float | None = None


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
                       strength: float | None = None) -> Scenario:
        """A copy with the command line's overrides applied.

        Raises :class:`ValueError` for ``robots`` on a team given as an explicit
        member list, and for out-of-range values.
        """
        sc = self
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
        return sc
