"""The world a team of robots lives in, as the rest of the library sees it.

A :class:`World` is whatever holds the robots and moves time on: the pymunk
simulator (:class:`~mapfocus.sim.world.SimWorld`), the scripted kinematic
backend (:class:`~mapfocus.sim.kinematic.ScriptedWorld`), the demo's arena
(:class:`~mapfocus.sim.demo.DemoWorld`). It offers four things:

* :attr:`World.robots` -- the robots, in a deterministic order (by id);
* :meth:`World.robot` -- one robot by id;
* :attr:`World.now` -- the world's clock (s: simulated, or the wall clock);
* :meth:`World.step` -- advance one step. A runtime that steps the world as
  one of its periodic entities passes its own time ``t``, which must be
  :attr:`World.now` (a world refuses to be stepped at another time); a
  caller that owns the clock passes nothing.

The protocol is generic in the kind of robot: every world's robots are at
least :class:`SensingRobot` s (an id, sensor processors, their own state, a
clock), and a world a :class:`~mapfocus.robot.team.Team` can drive is a
``World[RobotAdapter]`` (:class:`~mapfocus.robot.adapter.RobotAdapter` adds the
commands: drive, grip, release, send).

>>> class Empty:
...     '''A world with no robots and a clock that counts steps.'''
...     def __init__(self):
...         self.ticks = 0
...     robots = ()
...     def robot(self, robot_id):
...         raise KeyError(robot_id)
...     @property
...     def now(self):
...         return self.ticks * 0.5
...     def step(self, t=None):
...         self.ticks += 1
>>> world = Empty()
>>> world.step(); isinstance(world, World), world.now
(True, 0.5)

A :class:`Delivery` records an item brought into the home area; both
simulated worlds keep their deliveries in this form.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, TypeVar, runtime_checkable

from mapfocus.model.modeler import SensorProcessor
from mapfocus.model.robotstate import RobotState

__all__ = ["Delivery", "SensingRobot", "World"]


@runtime_checkable
class SensingRobot(Protocol):
    """What every world's robot offers: its id, its sensor processors (which
    the World Modeler runs), its own state and its clock."""

    @property
    def robot_id(self) -> str: ...

    def sensors(self) -> Sequence[SensorProcessor]:
        """The robot's sensor processors (camera, range scanners, radio, ...)."""
        ...

    def state(self) -> RobotState:
        """The robot's own current state (pose, heading, time, held item)."""
        ...

    def now(self) -> float:
        """The robot's clock (s)."""
        ...


R_co = TypeVar("R_co", bound=SensingRobot, covariant=True)


@runtime_checkable
class World(Protocol[R_co]):
    """Robots and a clock that steps (see the module's documentation)."""

    @property
    def robots(self) -> Sequence[R_co]:
        """Every robot, in a deterministic order (by id)."""
        ...

    def robot(self, robot_id: str) -> R_co:
        """The robot ``robot_id`` (KeyError if there is none)."""
        ...

    @property
    def now(self) -> float:
        """The world's clock (s)."""
        ...

    def step(self, t: float | None = None) -> None:
        """Advance one step; ``t``, when a runtime gives it, must be :attr:`now`."""
        ...


@dataclass(frozen=True)
class Delivery:
    """An item brought into the home area: which, by which robot, when (s).

    >>> d = Delivery("i3", "r1", 12.5)
    >>> d.event
    'home i3 by r1'
    """

    item: str
    robot: str
    time: float

    @property
    def event(self) -> str:
        """The delivery as a trace event."""
        return f"home {self.item} by {self.robot}"
