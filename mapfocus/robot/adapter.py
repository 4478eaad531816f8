"""The robot adapter: what a simulator or a real robot implements.

Behaviours never touch hardware or physics directly. Every action primitive
reads the robot through this interface and commands it through it:

* **in**: :meth:`RobotAdapter.sensors` gives the sensor processors the World
  Modeler runs (the radio among them: received messages are readings), and
  :meth:`RobotAdapter.state` the robot's own state (pose from the GPS-like
  device, heading, held item from the gripper sensor);
* **out**: :meth:`RobotAdapter.drive` sets a velocity command,
  :meth:`RobotAdapter.grip` / :meth:`RobotAdapter.release` work the gripper,
  :meth:`RobotAdapter.send` hands a message to the communication device.

Commands are non-blocking: they set what the robot does until the next
command; a behaviour's ``update()`` issues them and returns at once. The
scripted kinematic backend (:mod:`mapfocus.sim.kinematic`) is the
reference implementation and the template for a real robot's adapter.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

from mapfocus.model.messages import Message
from mapfocus.model.modeler import SensorProcessor
from mapfocus.model.robotstate import RobotState

__all__ = ["RobotAdapter"]


@runtime_checkable
class RobotAdapter(Protocol):
    """One robot, as the behaviours see it."""

    robot_id: str

    def sensors(self) -> Sequence[SensorProcessor]:
        """The robot's sensor processors (camera, range scanners, radio, ...)."""
        ...

    def state(self) -> RobotState:
        """The robot's own current state (pose, heading, time, held item)."""
        ...

    def now(self) -> float:
        """The robot's clock (simulated or wall-clock seconds)."""
        ...

    def drive(self, vx: float, vy: float) -> None:
        """Command a planar velocity (m/s, room frame); (0, 0) stops."""
        ...

    def grip(self) -> bool:
        """Close the gripper; True if something is caught (the gripper sensor)."""
        ...

    def release(self) -> None:
        """Open the gripper."""
        ...

    def send(self, message: Message) -> None:
        """Hand ``message`` to the communication device (unicast or broadcast)."""
        ...
