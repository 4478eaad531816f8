"""The robot's own current state, as the focus metrics and the Selector see it.

IsLocal(obj, CurrentState) in Algorithm 1 reads this state: the robot's pose
and heading, the simulated or wall-clock time, the item it holds, its current
partner in a cooperative behaviour and the behaviour it runs.

>>> from mapfocus.model.space import Point
>>> s = RobotState("r1", Point(1, 1), heading=0.0, time=0.0)
>>> s.advanced(0.5).time, s.turned(1.0).heading, s.with_partner("r2").partner
(0.5, 1.0, 'r2')
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from mapfocus.model.space import Point

__all__ = ["RobotState"]


@dataclass(frozen=True, slots=True)
class RobotState:
    """An immutable snapshot of one robot's own state."""

    robot_id: str
    pose: Point = Point(0.0, 0.0, 0.0)  # noqa: RUF009  (an immutable tuple)
    heading: float = 0.0
    time: float = 0.0
    held_item: str | None = None
    partner: str | None = None
    behaviour: str | None = None

    def moved_to(self, pose: Point, heading: float | None = None) -> RobotState:
        h = self.heading if heading is None else heading
        return dataclasses.replace(self, pose=pose, heading=h)

    def turned(self, heading: float) -> RobotState:
        return dataclasses.replace(self, heading=heading)

    def advanced(self, time: float) -> RobotState:
        return dataclasses.replace(self, time=time)

    def with_partner(self, partner: str | None) -> RobotState:
        return dataclasses.replace(self, partner=partner)

    def holding(self, item: str | None) -> RobotState:
        return dataclasses.replace(self, held_item=item)

    def running(self, behaviour: str | None) -> RobotState:
        return dataclasses.replace(self, behaviour=behaviour)
