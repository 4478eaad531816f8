"""Where a scenario's items and robots start: the seeded layout, and whether it fits.

The simulator lays a scenario out before anything moves: the items at
their given positions or scattered at random outside the home area, apart
from each other; then each robot (in id order) at its given start or at a
random spot clear of the walls, the items and the robots placed before it;
a robot without a heading gets a random one. Every draw comes from one
generator seeded by the scenario's seed (stream :data:`LAYOUT_STREAM`), so
the layout depends on the seed, the arena, the items and the team only.

These are pure functions, with no physics: :func:`plan` is the layout the
simulator uses (:class:`~mapfocus.sim.world.SimWorld`), and :func:`check`
runs the same draws to tell, before any simulation, whether the team and
its items fit -- ``mapfocus validate`` reports a team that does not with
the file position of the team's entry. Random placement gives up on a body
after :data:`TRIES` draws that all collide, which happens long before the
bodies would cover the arena.

They read a scenario through :class:`LayoutScenario`, the part of
:class:`~mapfocus.lang.scenario.Scenario` a layout depends on.

>>> from mapfocus.lang.scenario import ArenaSpec, RobotType, Scenario, TeamSpec
>>> sc = Scenario("s", robot_types={"bot": RobotType("bot")}, team=TeamSpec(size=3))
>>> layout = plan(sc)
>>> sorted(layout.starts), len(layout.items)
(['r0', 'r1', 'r2'], 10)
>>> crowd = Scenario("crowd", robot_types={"bot": RobotType("bot", radius=1.0)},
...                  team=TeamSpec(size=50), arena=ArenaSpec(width=5, height=5))
>>> print(check(crowd))
<scenario>: cannot place 50 robots in the arena
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import numpy as np

from mapfocus.errors import MapFocusError

__all__ = [
    "LAYOUT_STREAM",
    "TRIES",
    "Box",
    "Layout",
    "LayoutError",
    "LayoutScenario",
    "check",
    "home_box",
    "plan",
]

#: The layout's generator stream of a scenario's seed: ``default_rng([seed, 0])``.
LAYOUT_STREAM = 0
#: Draws per body when scattering items and placing robots at random.
TRIES = 10_000

#: An axis-aligned box ``(x0, y0, x1, y1)`` (m).
Box = tuple[float, float, float, float]


class LayoutError(MapFocusError, ValueError):
    """The scenario's items or robots do not fit in the arena.

    ``part`` is ``"items"`` or ``"robots"``, ``reason`` the message without
    the file name (``where``) in front.
    """

    def __init__(self, where: str, reason: str, *, part: Literal["items", "robots"]) -> None:
        super().__init__(f"{where}: {reason}")
        self.where, self.reason, self.part = where, reason, part

    def __reduce__(self) -> tuple[Any, ...]:
        # Pickled by its fields: a sweep's worker process sends it back whole
        # (the default, ``LayoutError(message)``, fails to unpickle and breaks
        # the process pool).
        return (_layout_error, (self.where, self.reason, self.part))


def _layout_error(where: str, reason: str, part: Literal["items", "robots"]) -> LayoutError:
    return LayoutError(where, reason, part=part)


# -- what a layout reads of a scenario ----------------------------------------------------
class _Arena(Protocol):
    @property
    def width(self) -> float: ...
    @property
    def height(self) -> float: ...
    @property
    def home_corner(self) -> str: ...
    @property
    def home_size(self) -> float: ...


class _Items(Protocol):
    @property
    def count(self) -> int: ...
    @property
    def radius(self) -> float: ...
    @property
    def margin(self) -> float: ...
    @property
    def positions(self) -> Sequence[tuple[float, float]] | None: ...


class _Body(Protocol):
    @property
    def radius(self) -> float: ...


class _Entry(Protocol):
    @property
    def id(self) -> str: ...
    @property
    def type(self) -> str: ...
    @property
    def position(self) -> tuple[float, float] | None: ...
    @property
    def heading(self) -> float | None: ...


class LayoutScenario(Protocol):
    """The part of a scenario a layout depends on (``path`` names it in errors)."""

    @property
    def path(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def arena(self) -> _Arena: ...
    @property
    def items(self) -> _Items: ...
    @property
    def robot_types(self) -> Mapping[str, _Body]: ...

    def robots(self) -> Sequence[_Entry]:
        """The team, by id."""
        ...


# -- the layout ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Layout:
    """Each item's position and each robot's start ``((x, y), heading)``, by id."""

    items: dict[str, tuple[float, float]]
    starts: dict[str, tuple[tuple[float, float], float]]


def home_box(arena: _Arena) -> Box:
    """The square home area in its corner of the arena.

    >>> from mapfocus.lang.scenario import ArenaSpec
    >>> home_box(ArenaSpec(width=10.0, height=8.0, home_corner="ne", home_size=2.0))
    (8.0, 6.0, 10.0, 8.0)
    """
    w, h, s = arena.width, arena.height, arena.home_size
    x0 = 0.0 if arena.home_corner in ("sw", "nw") else w - s
    y0 = 0.0 if arena.home_corner in ("sw", "se") else h - s
    return (x0, y0, x0 + s, y0 + s)


def plan(sc: LayoutScenario) -> Layout:
    """The layout of ``sc``; raises :class:`LayoutError` if it does not fit."""
    rng = np.random.default_rng([sc.seed, LAYOUT_STREAM])
    items = _scatter_items(sc, rng)
    return Layout(items, _place_robots(sc, items, rng))


def check(sc: LayoutScenario) -> LayoutError | None:
    """Why ``sc`` cannot be laid out, or None if it can (the draws of :func:`plan`)."""
    try:
        plan(sc)
    except LayoutError as exc:
        return exc
    return None


def _outside(box: Box, x: float, y: float, pad: float) -> bool:
    x0, y0, x1, y1 = box
    return not (x0 - pad <= x <= x1 + pad and y0 - pad <= y <= y1 + pad)


def _scatter_items(sc: LayoutScenario, rng: np.random.Generator) -> dict[str, tuple[float, float]]:
    """Items at their given positions, or scattered outside home, apart."""
    spec = sc.items
    if spec.positions is not None:
        return {f"i{k}": (float(x), float(y)) for k, (x, y) in enumerate(spec.positions)}
    home, lo = home_box(sc.arena), max(spec.margin, spec.radius)
    hi_x, hi_y = sc.arena.width - lo, sc.arena.height - lo
    if spec.count and (hi_x < lo or hi_y < lo or _crowded(
            spec.count * math.pi * (1.5 * spec.radius) ** 2, sc.arena, 3 * spec.radius)):
        raise LayoutError(sc.path, f"cannot scatter {spec.count} items in the arena",
                          part="items")
    placed: dict[str, tuple[float, float]] = {}
    for k in range(spec.count):
        for _ in range(TRIES):
            x, y = float(rng.uniform(lo, hi_x)), float(rng.uniform(lo, hi_y))
            if _outside(home, x, y, spec.radius) and all(
                    math.dist((x, y), p) >= 3 * spec.radius for p in placed.values()):
                placed[f"i{k}"] = (x, y)
                break
        else:
            raise LayoutError(sc.path, f"cannot scatter {spec.count} items in the arena",
                              part="items")
    return placed


def _place_robots(sc: LayoutScenario, items: dict[str, tuple[float, float]],
                  rng: np.random.Generator) -> dict[str, tuple[tuple[float, float], float]]:
    """Each robot's start and heading: given, or drawn (in id order) apart
    from walls, items and each other."""
    entries = sc.robots()
    drawn = [sc.robot_types[e.type].radius for e in entries if e.position is None]
    if drawn and (2 * (max(drawn) + 0.05) > min(sc.arena.width, sc.arena.height) or _crowded(
            sum(math.pi * (r + 0.025) ** 2 for r in drawn), sc.arena, 0.0)):
        raise LayoutError(sc.path, f"cannot place {len(entries)} robots in the arena",
                          part="robots")
    bodies: list[tuple[float, float, float]] = [(x, y, sc.items.radius) for x, y in items.values()]
    out: dict[str, tuple[tuple[float, float], float]] = {}
    for entry in entries:
        r = sc.robot_types[entry.type].radius
        heading = float(rng.uniform(-math.pi, math.pi)) if entry.heading is None \
            else float(entry.heading)
        if entry.position is not None:
            pos = (float(entry.position[0]), float(entry.position[1]))
        else:
            pos = _free_spot(sc, r, bodies, rng, team=len(entries))
        bodies.append((*pos, r))
        out[entry.id] = (pos, heading)
    return out


def _crowded(area: float, arena: _Arena, pad: float) -> bool:
    """Whether discs of total ``area`` that may not overlap cannot all lie in the
    arena grown by ``pad``: then no draw can place them, and :func:`plan` says
    so at once instead of after :data:`TRIES` draws per body (a million robots
    took a minute). Only impossible layouts are cut short, so every layout
    that the draws find is the one they found before."""
    return area > (arena.width + pad) * (arena.height + pad)


def _free_spot(sc: LayoutScenario, r: float, bodies: list[tuple[float, float, float]],
               rng: np.random.Generator, *, team: int) -> tuple[float, float]:
    lo = r + 0.05
    for _ in range(TRIES):
        x = float(rng.uniform(lo, sc.arena.width - lo))
        y = float(rng.uniform(lo, sc.arena.height - lo))
        if all(math.dist((x, y), (bx, by)) >= r + br + 0.05 for bx, by, br in bodies):
            return (x, y)
    raise LayoutError(sc.path, f"cannot place {team} robots in the arena", part="robots")
