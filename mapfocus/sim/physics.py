"""Rigid-body physics of the arena, on pymunk: the only module that imports it.

:class:`Physics` owns one :class:`pymunk.Space` with a fixed time step:
four static walls, one dynamic disc per robot (velocity-limited drive: the
commanded velocity is capped at the robot's top speed and imposed on the
body each step, collisions then correct positions), and one dynamic disc per
item on the floor (pushed by robots, slowed by floor friction). A held item
leaves the space and rides in front of its holder; released, it comes back
where it was dropped. Speeds must stay below (robot radius + wall
thickness) / dt or a body may tunnel through a wall: the simulator caps
every drive at the robot's top speed. Bodies are added in id order and every loop runs in id
order, so equal inputs give bit-identical states.

>>> ph = Physics(width=10, height=10, dt=0.05)
>>> ph.add_robot("r0", (1.0, 1.0), radius=0.15, mass=5.0)
>>> ph.add_item("i0", (3.0, 1.0), radius=0.1, mass=0.5)
>>> ph.set_velocity("r0", 1.0, 0.0)
>>> for _ in range(20):
...     ph.step()
>>> x, y = ph.robot_position("r0"); round(x, 2), round(y, 2)
(2.0, 1.0)
>>> ph.set_velocity("r0", -1.0, 0.0)      # into the west wall: it stops there
>>> for _ in range(100):
...     ph.step()
>>> round(ph.robot_position("r0")[0], 2)
0.15
"""

from __future__ import annotations

import math

from mapfocus.extras import require

require("sim", "pymunk")  # a one-line install hint, not a traceback, when it is missing

import pymunk  # noqa: E402

__all__ = ["ITEM_DAMPING", "Physics"]

#: Collision categories: walls, robots, items.
_WALL, _ROBOT, _ITEM = 1, 2, 3
#: The floor's friction on items: the fraction of their speed kept per second.
ITEM_DAMPING = 0.02


class Physics:
    """The arena's bodies; positions in metres, velocities in m/s."""

    def __init__(self, *, width: float, height: float, dt: float,
                 wall_thickness: float = 0.1) -> None:
        self.width, self.height, self.dt = float(width), float(height), float(dt)
        self.space = pymunk.Space()
        self.space.iterations = 20
        self._robots: dict[str, tuple[pymunk.Body, pymunk.Circle]] = {}
        self._items: dict[str, tuple[pymunk.Body, pymunk.Circle]] = {}
        self._held: set[str] = set()
        self._add_walls(wall_thickness)

    def _add_walls(self, thickness: float) -> None:
        # Thick walls outside the arena (at least 0.5 m): nothing tunnels through.
        w, h, r = self.width, self.height, max(thickness, 0.5) / 2
        static = self.space.static_body
        corners = [(-r, -r), (w + r, -r), (w + r, h + r), (-r, h + r)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            seg = pymunk.Segment(static, a, b, r)
            seg.friction, seg.elasticity, seg.collision_type = 0.5, 0.0, _WALL
            self.space.add(seg)

    # -- bodies ------------------------------------------------------------------
    def add_robot(self, robot_id: str, position: tuple[float, float], *, radius: float,
                  mass: float) -> None:
        body = pymunk.Body(mass, math.inf)  # no rotation: heading is the drive's
        body.position = position
        shape = pymunk.Circle(body, radius)
        shape.friction, shape.elasticity, shape.collision_type = 0.3, 0.0, _ROBOT
        self.space.add(body, shape)
        self._robots[robot_id] = (body, shape)

    def add_item(self, item_id: str, position: tuple[float, float], *, radius: float,
                 mass: float) -> None:
        body = pymunk.Body(mass, pymunk.moment_for_circle(mass, 0, radius))
        body.position = position
        shape = pymunk.Circle(body, radius)
        shape.friction, shape.elasticity, shape.collision_type = 0.3, 0.0, _ITEM
        self.space.add(body, shape)
        self._items[item_id] = (body, shape)

    def remove_item(self, item_id: str) -> None:
        """Take an item out of the world (delivered)."""
        body, shape = self._items.pop(item_id)
        if item_id not in self._held:
            self.space.remove(body, shape)
        self._held.discard(item_id)

    def hold(self, item_id: str) -> None:
        """The item leaves the floor: it rides with its holder (see :meth:`place`)."""
        if item_id not in self._held:
            body, shape = self._items[item_id]
            self.space.remove(body, shape)
            self._held.add(item_id)

    def drop(self, item_id: str, position: tuple[float, float]) -> None:
        """Put a held item back on the floor at ``position``, at rest."""
        if item_id in self._held:
            body, shape = self._items[item_id]
            body.position, body.velocity, body.angular_velocity = position, (0.0, 0.0), 0.0
            self.space.add(body, shape)
            self._held.discard(item_id)

    def place(self, item_id: str, position: tuple[float, float]) -> None:
        """Move a held item with its holder."""
        self._items[item_id][0].position = position

    # -- driving and stepping ----------------------------------------------------
    def set_velocity(self, robot_id: str, vx: float, vy: float) -> None:
        self._robots[robot_id][0].velocity = (vx, vy)

    def step(self) -> None:
        """Advance ``dt``; floor friction slows the items on the floor."""
        keep = ITEM_DAMPING ** self.dt
        for item_id, (body, _) in self._items.items():
            if item_id not in self._held:
                vx, vy = body.velocity
                body.velocity = (vx * keep, vy * keep)
                body.angular_velocity *= keep
        self.space.step(self.dt)
        # A drive keeps pushing into a wall it touches, and pymunk's soft contact
        # gives way a little each step: hold every body inside the walls.
        for bodies in (self._robots, self._items):
            for body, shape in bodies.values():
                r = shape.radius
                x, y = body.position
                cx, cy = min(max(x, r), self.width - r), min(max(y, r), self.height - r)
                if (cx, cy) != (x, y):
                    body.position = (cx, cy)

    # -- queries -----------------------------------------------------------------
    def robot_position(self, robot_id: str) -> tuple[float, float]:
        p = self._robots[robot_id][0].position
        return (float(p.x), float(p.y))

    def robot_velocity(self, robot_id: str) -> tuple[float, float]:
        v = self._robots[robot_id][0].velocity
        return (float(v.x), float(v.y))

    def item_position(self, item_id: str) -> tuple[float, float]:
        p = self._items[item_id][0].position
        return (float(p.x), float(p.y))

    def item_ids(self) -> list[str]:
        return list(self._items)
