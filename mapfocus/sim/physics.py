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

:class:`FastPhysics` is the same arena stepped in batches (``pymunk.batch``
and numpy instead of one cffi call per body and property), bit for bit the
same states; :class:`Physics` is the reference it is tested against.
"""

from __future__ import annotations

import math
from itertools import chain
from typing import Any

import numpy as np

from mapfocus.extras import require

require("sim", "pymunk")  # a one-line install hint, not a traceback, when it is missing

import pymunk  # noqa: E402
import pymunk.batch as batch  # noqa: E402

__all__ = ["ITEM_DAMPING", "FastPhysics", "Physics"]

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


#: The batch fields :class:`FastPhysics` reads and writes (see :mod:`pymunk.batch`).
_F = batch.BodyFields
_VEL_FIELDS = _F.VELOCITY | _F.ANGULAR_VELOCITY            # written: [vx, vy, w] per record
_READ_FIELDS = _F.BODY_ID | _F.POSITION | _VEL_FIELDS      # read: [x, y, vx, vy, w]


class FastPhysics(Physics):
    """:class:`Physics` stepped in batches: the same bodies, bit for bit the same states.

    What differs, and why it is exact:

    * **One read per step.** After ``Space.step``, one
      :func:`pymunk.batch.get_space_bodies` reads every body's position,
      velocity and angular velocity (and id: pymunk's order of bodies changes
      when one leaves the space, so records are mapped to bodies by id again
      whenever a body left, came back or was added; a body copied has a new
      id, so a copy maps afresh too).
    * **Damping.** The velocities of that read are the next step's (nothing
      else changes a velocity in between: :meth:`drop` puts a body back, and
      then the next step reads afresh); numpy multiplies them by ``keep`` for
      the items and by 1.0 (exact) for the rest, the same IEEE product as
      ``vx * keep``; the robots' rows get the velocities :meth:`set_velocity`
      asked for (held back until the step: nothing reads them in between,
      :meth:`robot_velocity` answers them); one
      :func:`pymunk.batch.set_space_bodies` writes them all (a value written
      back unchanged is the same double). ``Space.damping`` is not used: it
      damps robots too, inside pymunk's integrator, in another order.
    * **Clamping.** numpy finds the bodies outside ``[r, side - r]`` in that
      read; only those (few, if any) are clamped, by the reference's own
      Python code through the ``position`` property (so pymunk sees the very
      same calls). Held items (outside the space) are checked as the
      reference checks them, on their cached positions.
    * **Queries.** Positions are answered from that read (the same doubles
      ``Body.position`` returns), patched by everything that moves a body
      between steps (:meth:`place`, :meth:`drop`, a clamp), so
      :meth:`robot_position` and :meth:`item_position` cost no cffi call.
    * **Neighbours.** :meth:`near` answers "which bodies may be within
      ``reach`` of a point" from a uniform grid built once per step, plus the
      bodies moved since; callers then apply their exact test to those
      candidates only. The grid only culls: a body it returns may be far, a
      body it leaves out is farther than ``reach``.

    The space itself is touched as the reference touches it (the same bodies
    added and removed in the same order), so pymunk's solver sees the same
    input and gives the same output.

    >>> ref, fast = Physics(width=4, height=4, dt=0.05), FastPhysics(width=4, height=4, dt=0.05)
    >>> for ph in (ref, fast):
    ...     ph.add_robot("r0", (1.0, 1.0), radius=0.15, mass=5.0)
    ...     ph.add_item("i0", (1.4, 1.0), radius=0.1, mass=0.5)
    ...     for _ in range(40):
    ...         ph.set_velocity("r0", 0.5, 0.0)
    ...         ph.step()
    >>> ref.item_position("i0") == fast.item_position("i0"), fast.near(3.6, 1.0, 0.5)
    (True, (['i0'], []))
    """

    def __init__(self, *, width: float, height: float, dt: float,
                 wall_thickness: float = 0.1, cell: float = 2.0) -> None:
        super().__init__(width=width, height=height, dt=dt, wall_thickness=wall_thickness)
        if not cell > 0:
            raise ValueError(f"the grid cell must be positive, not {cell!r}")
        #: The neighbour grid's cell side (m): about the largest query reach.
        self.cell = float(cell)
        # Every body ever added, by "slot" (the order of adding): id, body, radius.
        self._names: list[str] = []
        self._is_item: list[bool] = []
        self._bodies: list[pymunk.Body] = []
        self._radii: list[float] = []
        self._robot_slot: dict[str, int] = {}
        self._item_slot: dict[str, int] = {}
        self._radius = np.zeros(0)
        # Positions by slot, always current (a removed item keeps its last one):
        # lists for the queries, an array for numpy (made again after an add).
        self._xs: list[float] = []
        self._ys: list[float] = []
        self._xy = np.zeros((0, 2))
        self._pending: dict[int, tuple[float, float]] = {}  # slot -> velocity for the step
        #: Slots moved since the grid was built (checked by :meth:`near` whatever the grid says).
        self._moved: list[int] = []
        self._init_batch()

    def _init_batch(self) -> None:
        # Which slot each of pymunk's body records is (its iteration order
        # changes when bodies leave and come back: mapped again then).
        self._read_buf: Any = None      # the batch read after each step
        self._write_buf: Any = None     # the batch write of velocities, over self._vel
        self._row_ids: bytes | None = None
        self._row_slots = np.zeros(0, dtype=np.intp)   # per record: slot, -1 for static
        self._slot_row = np.zeros(0, dtype=np.intp)    # per slot: its record, -1 if none
        self._dyn_rows = np.zeros(0, dtype=np.intp)    # the records of our bodies
        self._dyn_slots = np.zeros(0, dtype=np.intp)   # and their slots
        self._damped = np.zeros(0, dtype=bool)         # per record: an item (damped)
        self._factor = np.ones((0, 1))                 # per record: keep or 1.0
        self._keep = math.nan                          # the keep _factor was made for
        self._lo = np.zeros((0, 2))                    # per dynamic record: (r, r)
        self._hi = np.zeros((0, 2))                    # and (width - r, height - r)
        self._held_slots = np.zeros(0, dtype=np.intp)  # held items (outside the space)
        self._held_lo = np.zeros((0, 2))               # and their bounds, as _lo, _hi
        self._held_hi = np.zeros((0, 2))
        self._held_set: frozenset[int] = frozenset()   # the held slots, for membership
        self._check_all_held = False                   # set when the held items changed
        self._vel = np.zeros((0, 3))
        # The last read ([x, y, vx, vy, w] per record): its velocities are the
        # next step's (unless a body left or came back: read again then).
        self._state: np.ndarray | None = None
        self._slot_of_id: dict[int, int] = {}
        self._grid: tuple[dict[int, tuple[int, int]], list[int], int] | None = None

    # A pymunk batch buffer cannot be copied or pickled, and a copied body has
    # a new id: a copy (``copy.deepcopy``, as ``bench sim`` makes) maps again.
    _TRANSIENT = ("_read_buf", "_write_buf", "_row_ids", "_row_slots", "_slot_row",
                  "_dyn_rows", "_dyn_slots", "_damped", "_factor", "_keep", "_lo", "_hi",
                  "_held_slots", "_held_lo", "_held_hi", "_held_set", "_check_all_held",
                  "_vel", "_state", "_slot_of_id", "_grid")

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for key in self._TRANSIENT:
            state.pop(key, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._init_batch()

    # -- bodies ------------------------------------------------------------------
    def _new_slot(self, name: str, is_item: bool, body: pymunk.Body, radius: float) -> int:
        slot = len(self._names)
        self._names.append(name)
        self._is_item.append(is_item)
        self._bodies.append(body)
        self._radii.append(radius)
        p = body.position
        self._xs.append(float(p.x))
        self._ys.append(float(p.y))
        self._moved.append(slot)  # not in a grid made before it came: a candidate anyway
        self._remap()
        return slot

    def _positions(self) -> np.ndarray:
        """Every slot's position as an (n, 2) array (made again after an add)."""
        if len(self._xy) != len(self._xs):
            self._xy = np.array([self._xs, self._ys], dtype=np.float64).T.copy()
            self._radius = np.array(self._radii, dtype=np.float64)
        return self._xy

    def add_robot(self, robot_id: str, position: tuple[float, float], *, radius: float,
                  mass: float) -> None:
        super().add_robot(robot_id, position, radius=radius, mass=mass)
        body, shape = self._robots[robot_id]
        self._robot_slot[robot_id] = self._new_slot(robot_id, False, body, shape.radius)

    def add_item(self, item_id: str, position: tuple[float, float], *, radius: float,
                 mass: float) -> None:
        super().add_item(item_id, position, radius=radius, mass=mass)
        body, shape = self._items[item_id]
        self._item_slot[item_id] = self._new_slot(item_id, True, body, shape.radius)

    def remove_item(self, item_id: str) -> None:
        super().remove_item(item_id)
        del self._item_slot[item_id]
        self._remap()

    def hold(self, item_id: str) -> None:
        super().hold(item_id)
        self._remap()

    def drop(self, item_id: str, position: tuple[float, float]) -> None:
        super().drop(item_id, position)
        self._remap()
        self._moved_to(self._item_slot[item_id])

    def place(self, item_id: str, position: tuple[float, float]) -> None:
        super().place(item_id, position)
        self._moved_to(self._item_slot[item_id])

    def _moved_to(self, slot: int) -> None:
        """Slot ``slot``'s body moved between steps: read it back (one cffi call)."""
        p = self._bodies[slot].position
        x, y = float(p.x), float(p.y)
        if len(self._xy) == len(self._xs):
            self._xy[slot] = (x, y)
        self._xs[slot], self._ys[slot] = x, y
        self._moved.append(slot)

    def _remap(self) -> None:
        """The space's bodies changed: map pymunk's records again, read afresh."""
        self._row_ids = None
        self._state = None

    def _map_rows(self, ids: np.ndarray) -> None:
        """Which slot each record is, from the records' body ids; what follows from it."""
        slot_of_id = self._slot_of_id
        if len(slot_of_id) != len(self._bodies):
            slot_of_id = self._slot_of_id = {b.id: s for s, b in enumerate(self._bodies)}
        slots = np.array([slot_of_id.get(i, -1) for i in ids.tolist()], dtype=np.intp)
        self._row_ids = ids.tobytes()
        self._row_slots = slots
        dyn = self._dyn_rows = np.flatnonzero(slots >= 0)
        self._dyn_slots = slots[dyn]
        self._slot_row = np.full(len(self._bodies), -1, dtype=np.intp)
        self._slot_row[self._dyn_slots] = dyn
        is_item = np.array([*self._is_item, False], dtype=bool)  # slot -1: the static body
        self._damped = is_item[slots]
        self._keep = math.nan
        self._positions()
        self._lo, self._hi = self._bounds(self._dyn_slots)
        # A body leaves or comes back only through hold, drop and remove_item,
        # each of which maps again: the held items are known until then.
        self._held_slots = np.array(sorted(self._item_slot[i] for i in self._held),
                                    dtype=np.intp)
        self._held_lo, self._held_hi = self._bounds(self._held_slots)
        self._held_set = frozenset(self._held_slots.tolist())
        self._check_all_held = True  # the held items' cached positions: all checked once
        self._vel = np.zeros((len(slots), 3))
        self._write_buf = batch.Buffer()
        self._write_buf.set_float_buf(self._vel)

    def _bounds(self, slots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(r, r)`` and ``(width - r, height - r)`` per slot (the same doubles as
        the reference's ``self.width - r``)."""
        r = self._radius[slots]
        return np.stack([r, r], axis=1), np.stack([self.width - r, self.height - r], axis=1)

    def _read(self) -> np.ndarray:
        """One batch read of every record: a (records, 5) view ``[x, y, vx, vy, w]``
        (valid until the next read)."""
        if self._read_buf is None:
            self._read_buf = batch.Buffer()
        buf = self._read_buf
        buf.clear()
        batch.get_space_bodies(self.space, _READ_FIELDS, buf)
        ids = np.frombuffer(buf.int_buf(), dtype=np.uintp)
        if self._row_ids is None or ids.tobytes() != self._row_ids:
            self._map_rows(ids)
        state = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(-1, 5)
        self._state = state
        return state

    # -- driving and stepping ----------------------------------------------------
    def set_velocity(self, robot_id: str, vx: float, vy: float) -> None:
        # Held back until the step writes every body's velocity in one batch.
        self._pending[self._robot_slot[robot_id]] = (vx, vy)

    def step(self) -> None:
        """Advance ``dt`` as :meth:`Physics.step` does, in batches (see the class)."""
        keep = ITEM_DAMPING ** self.dt
        state = self._state if self._state is not None else self._read()
        if keep != self._keep:  # per record: keep for the items, 1.0 (exact) for the rest
            self._factor = np.where(self._damped, keep, 1.0)[:, None]
            self._keep = keep
        vel = self._vel
        np.multiply(state[:, 2:5], self._factor, out=vel)  # the same product as vx * keep
        if self._pending:  # Python floats to doubles: exact, as cffi converts them
            self._write_pending(vel)
        batch.set_space_bodies(self.space, _VEL_FIELDS, self._write_buf)
        self.space.step(self.dt)
        moved = self._moved
        state = self._read()
        p = state[self._dyn_rows, :2]
        xy = self._positions()
        xy[self._dyn_slots] = p
        self._xs, self._ys = xy[:, 0].tolist(), xy[:, 1].tolist()
        self._moved = []
        self._grid = None
        # The reference's clamp, for the bodies it would move only.
        clamp = _outside(p, self._lo, self._hi, self._dyn_slots)
        # Held items are outside the space: the step does not move them, only
        # place/drop do (each recorded in _moved), and a clamp leaves them
        # inside. So the reference's check of every held item can only move
        # one placed since the last step (or all, when the held set changed).
        if self._check_all_held:
            self._check_all_held = False
            if len(self._held_slots):
                clamp += _outside(xy[self._held_slots], self._held_lo, self._held_hi,
                                  self._held_slots)
        elif moved and self._held_set:
            clamp += self._held_outside(moved)
        for slot in clamp:
            body, r = self._bodies[slot], self._radii[slot]
            px, py = self._xs[slot], self._ys[slot]  # Body.position's doubles
            cx, cy = min(max(px, r), self.width - r), min(max(py, r), self.height - r)
            if (cx, cy) != (px, py):
                body.position = (cx, cy)
                self._moved_to(slot)

    #: Up to this many pending velocities are written one by one (a memoryview
    #: store each); above it, two fromiter calls and one fancy-indexed store.
    _PENDING_LOOP = 40

    def _write_pending(self, vel: np.ndarray) -> None:
        """Write the velocities :meth:`set_velocity` asked for into ``vel``'s rows."""
        pending = self._pending
        if len(pending) <= self._PENDING_LOOP:
            rows, out = self._slot_row, memoryview(vel)  # type: ignore[arg-type]
            for slot, (vx, vy) in pending.items():
                row = int(rows[slot])
                out[row, 0] = vx  # type: ignore[call-overload]
                out[row, 1] = vy  # type: ignore[call-overload]
        else:
            slots = np.fromiter(pending, dtype=np.intp, count=len(pending))
            flat = np.fromiter(chain.from_iterable(pending.values()), dtype=np.float64,
                               count=2 * len(pending))
            vel[self._slot_row[slots], :2] = flat.reshape(-1, 2)
        pending.clear()

    def _held_outside(self, moved: list[int]) -> list[int]:
        """The held slots among ``moved`` outside their bounds (the reference's test)."""
        held, xs, ys, radii = self._held_set, self._xs, self._ys, self._radii
        out: list[int] = []
        for slot in sorted(set(moved)):
            if slot in held:
                r, x, y = radii[slot], xs[slot], ys[slot]
                if x < r or y < r or x > self.width - r or y > self.height - r:
                    out.append(slot)
        return out

    def exchange(self) -> None:
        """What a step costs beyond ``Space.step`` and this layer's numpy: one
        :func:`pymunk.batch` write of every body's velocity and one read of
        every body's state, with nothing computed and nothing stepped (the
        velocities written are those just read, so nothing changes). ``bench
        sim`` times it as the floor of a layer that reads and writes the space
        once per step."""
        state = self._read()
        self._vel[:] = state[:, 2:5]
        batch.set_space_bodies(self.space, _VEL_FIELDS, self._write_buf)

    # -- queries -----------------------------------------------------------------
    def robot_position(self, robot_id: str) -> tuple[float, float]:
        slot = self._robot_slot[robot_id]
        return (self._xs[slot], self._ys[slot])

    def robot_velocity(self, robot_id: str) -> tuple[float, float]:
        pending = self._pending.get(self._robot_slot[robot_id])
        return super().robot_velocity(robot_id) if pending is None else pending

    def item_position(self, item_id: str) -> tuple[float, float]:
        slot = self._item_slot[item_id]
        return (self._xs[slot], self._ys[slot])

    def item_rows(self) -> list[tuple[str, float, float]]:
        """``(id, x, y)`` of every item, in :meth:`item_ids`' order: what
        :meth:`item_position` gives for each, in one pass (the trace asks every
        step). The slots are added and removed with the items, so their order
        is the items' order."""
        xs, ys = self._xs, self._ys
        return [(i, xs[s], ys[s]) for i, s in self._item_slot.items()]

    def near(self, x: float, y: float, reach: float) -> tuple[list[str], list[str]]:
        """Items and robots (ids, each in the order they were added) that may be
        within ``reach`` of ``(x, y)``: every one that is, maybe some that are
        not (the caller applies its exact test). Delivered items are left out.

        The grid is of the positions at the last step (built at the first
        query after it); a body moved since is always a candidate. The reach
        is widened by a hair so that rounding at a cell's edge loses nothing.
        """
        names, is_item, live = self._names, self._is_item, self._item_slot
        items: list[str] = []
        robots: list[str] = []
        for slot in self._near_slots(x, y, reach):
            name = names[slot]
            if not is_item[slot]:
                robots.append(name)
            elif live.get(name) == slot:
                items.append(name)
        return items, robots

    def near_rows(self, x: float, y: float, reach: float
                  ) -> tuple[list[tuple[str, float, float]], list[tuple[str, float, float]]]:
        """:meth:`near`'s items and robots, each with its position (what
        :meth:`item_position` and :meth:`robot_position` give): the camera
        reads every candidate's position, so they come in the same pass."""
        names, is_item, live, xs, ys = self._names, self._is_item, self._item_slot, \
            self._xs, self._ys
        items: list[tuple[str, float, float]] = []
        robots: list[tuple[str, float, float]] = []
        for slot in self._near_slots(x, y, reach):  # near's loop, with the positions
            name = names[slot]
            if not is_item[slot]:
                robots.append((name, xs[slot], ys[slot]))
            elif live.get(name) == slot:
                items.append((name, xs[slot], ys[slot]))
        return items, robots

    def _near_slots(self, x: float, y: float, reach: float) -> list[int]:
        """The slots of :meth:`near`'s candidates, in increasing order."""
        cells, order, moved = self._grid if self._grid is not None else self._build_grid()
        c, reach = self.cell, reach * (1 + 1e-9) + 1e-9
        i0, i1 = math.floor((x - reach) / c), math.floor((x + reach) / c)
        j0, j1 = math.floor((y - reach) / c), math.floor((y + reach) / c)
        found: set[int] = set(self._moved[moved:])
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                span = cells.get(i * _GRID_STRIDE + j)
                if span is not None:
                    found.update(order[span[0]:span[1]])
        return sorted(found)

    def _build_grid(self) -> tuple[dict[int, tuple[int, int]], list[int], int]:
        """Every slot by cell, in one numpy pass (cells keyed ``i * stride + j``)."""
        cell = np.floor(self._positions() / self.cell).astype(np.int64)
        keys = cell[:, 0] * _GRID_STRIDE + cell[:, 1]
        order = np.argsort(keys, kind="stable")
        sorted_keys = keys[order]
        starts = np.flatnonzero(np.r_[True, sorted_keys[1:] != sorted_keys[:-1]]) \
            if len(keys) else np.zeros(0, dtype=np.intp)
        ends = np.r_[starts[1:], len(keys)].astype(np.intp)
        cells = dict(zip(sorted_keys[starts].tolist(),
                         zip(starts.tolist(), ends.tolist(), strict=True), strict=True))
        self._grid = (cells, order.tolist(), len(self._moved))
        return self._grid

    def robot_slots(self) -> tuple[list[str], np.ndarray]:
        """Robot ids in the order they were added and their (n, 2) positions."""
        ids = list(self._robot_slot)
        slots = np.fromiter(self._robot_slot.values(), dtype=np.intp, count=len(ids))
        return ids, self._positions()[slots]


def _outside(p: np.ndarray, lo: np.ndarray, hi: np.ndarray, slots: np.ndarray) -> list[int]:
    """The slots whose position ``p`` is below ``lo`` or above ``hi`` on an axis:
    exactly those the reference's ``min(max(x, r), side - r) != x`` would move."""
    bad = p < lo
    bad |= p > hi
    if not bad.any():  # the common case: nobody pushed through a wall
        return []
    flat = bad.ravel().nonzero()[0]  # (row, axis), flattened
    return sorted(set(slots[flat >> 1].tolist()))


#: Cell keys ``i * stride + j``: unique while ``|j|`` stays under half a million cells.
_GRID_STRIDE = 1 << 20
