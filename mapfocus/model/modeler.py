"""The World Modeler: the only writer of the world model (section 3.1).

Sensor processors turn readings into world-model operations; the modeler
applies them, one batch atomically, and keeps the change log that readers
consume. A communication device is just another sensor: received messages are
interpreted into objects of type ``communication`` or ``intention``; and a
message whose declaration says what it ``becomes`` (an item report: the item
it reports) also becomes that object, here, whatever the world the robot is
in (:meth:`WorldModeler.apply`).

A :class:`SensorProcessor` has two halves, so that both runtimes can drive
the same code:

* :meth:`~SensorProcessor.read` acquires a raw reading from the device
  (a simulator's sensor model, or the robot's driver);
* :meth:`~SensorProcessor.interpret` turns it into :data:`Op` s, reading the
  current world model through a snapshot ("also on the basis of the current
  state of the world model"). This is where a camera spends its 200 ms.

The runtimes (:mod:`mapfocus.runtime`) decide when each sensor runs; the
modeler only serialises the writes.

Sensors that run at the same time
---------------------------------
In the threaded runtime sensors interpret concurrently, each against its own
snapshot, and the modeler applies each batch atomically -- but a batch is
built from a snapshot that another sensor's batch may have overtaken. Pick
the operation by what the sensor's write depends on:

* :class:`Upsert` -- the value sensed now, whatever the model holds (a
  position, a range reading, a received message): last writer wins, and two
  sensors reporting the same new id both succeed. What every shipped sensor
  writes; never fails because of another sensor.
* :class:`CompareAndSet` -- a value computed *from* what the snapshot held (a
  tracker merging a detection into a track, a counter, a "claimed by"
  attribute): written only if the object is still the one read (every write
  puts a new immutable object, so the object read is its version; ``None``:
  only if the id is still absent). Otherwise the whole batch is refused
  with :class:`~mapfocus.errors.WriteConflictError`, nothing written, and
  :meth:`WorldModeler.process` (what the threaded runtime calls) interprets
  the reading again against a new snapshot, up to ``retries`` times. No
  update is lost, and two sensors inserting the same new id do not fail:
  the second one reads the first one's object and merges into it.
* :class:`Insert`, :class:`Update`, :class:`Delete` -- when the id's presence
  is a fact the sensor owns (an id only it creates): they refuse a batch
  whose id is present (absent) with
  :class:`~mapfocus.errors.DuplicateObjectError`
  (:class:`~mapfocus.errors.ObjectNotFoundError`), which is not retried.
  ``Delete(..., missing_ok=True)`` is safe for concurrent sensors.

The simulated runtimes apply a sensor's batch ``latency`` s after the
snapshot it was computed from, and do not retry: if another sensor wrote the
same object in between, the conflict is raised there (deterministically).
Give a compare-and-set sensor no latency there, or one writer per object.

>>> wm = WorldModeler()
>>> def bump(snapshot):                       # read-modify-write, made safe
...     old = snapshot.get("n")
...     n = 0 if old is None else old.attributes["n"]
...     return [CompareAndSet(WorldObject("n", "counter", attributes={"n": n + 1}), old)]
>>> stale = wm.view.snapshot()
>>> _ = wm.apply(bump(wm.view.snapshot()))    # another sensor got there first
>>> wm.apply(bump(stale))
Traceback (most recent call last):
...
mapfocus.errors.WriteConflictError: object 'n' changed since it was read (compare-and-set)
>>> _ = wm.apply(bump(wm.view.snapshot())); wm.view.get("n").attributes["n"]
2

>>> from mapfocus.model.space import Point
>>> from mapfocus.model.worldobject import WorldObject
>>> wm = WorldModeler()
>>> wm.apply([Insert(WorldObject("i1", "item", Point(1, 1))),
...           Upsert(WorldObject("i2", "item", Point(2, 2)))])
2
>>> wm.apply([Delete("i1")]); sorted(wm.view.snapshot())
3
['i2']
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, TypeAlias, runtime_checkable

from mapfocus.errors import (
    DuplicateObjectError,
    ObjectNotFoundError,
    UnknownTypeError,
    WriteConflictError,
)
from mapfocus.model.objecttypes import TypeRegistry
from mapfocus.model.worldmodel import DEFAULT_HISTORY, Snapshot, WorldModel, WorldModelView
from mapfocus.model.worldobject import WorldObject

__all__ = [
    "DEFAULT_RETRIES",
    "CompareAndSet",
    "Delete",
    "Insert",
    "Op",
    "SensorProcessor",
    "Update",
    "Upsert",
    "WorldModeler",
]

#: How many times :meth:`WorldModeler.process` interprets a reading again
#: after a compare-and-set conflict before it gives up.
DEFAULT_RETRIES = 64


@dataclass(frozen=True, slots=True)
class Insert:
    """Add a new object; its id must not be in the model."""

    obj: WorldObject


@dataclass(frozen=True, slots=True)
class Update:
    """Replace an existing object by a new value with the same id."""

    obj: WorldObject


@dataclass(frozen=True, slots=True)
class Upsert:
    """Insert, or update when the id is already there."""

    obj: WorldObject


@dataclass(frozen=True, slots=True)
class Delete:
    """Remove an object; ``missing_ok`` makes deleting an absent id a no-op."""

    object_id: str
    missing_ok: bool = False


@dataclass(frozen=True, slots=True)
class CompareAndSet:
    """Write ``obj`` (insert or update) only if the model still holds ``expected``
    under its id: the very object read from a snapshot, or None for "still
    absent". Otherwise the batch is refused with
    :class:`~mapfocus.errors.WriteConflictError` (see the module docstring)."""

    obj: WorldObject
    expected: WorldObject | None


Op: TypeAlias = Insert | Update | Upsert | Delete | CompareAndSet


@runtime_checkable
class SensorProcessor(Protocol):
    """A sensor and its interpretation, run concurrently with the others.

    ``period`` is the time between acquisitions (s); ``latency`` is the
    interpretation time the simulated runtime charges (s; the threaded
    runtime takes however long :meth:`interpret` really takes). A processor
    busy interpreting skips the acquisitions that fall due meanwhile, as a
    frame grabber drops frames.
    """

    name: str
    period: float
    latency: float

    def read(self, t: float) -> Any:
        """Acquire a raw reading at time ``t``; None means nothing to report."""
        ...

    def interpret(self, reading: Any, world: Snapshot, t: float) -> Iterable[Op]:
        """World-model operations for ``reading`` (must not block other sensors)."""
        ...


class WorldModeler:
    """Owns a :class:`~mapfocus.model.worldmodel.WorldModel`; applies operations to it.

    With ``types`` given, every inserted or updated object is checked against
    the declared types and attributes, and a bad one is refused with
    :class:`~mapfocus.errors.UnknownTypeError` before anything is written.
    """

    def __init__(
        self,
        *,
        types: TypeRegistry | None = None,
        history: int = DEFAULT_HISTORY,
        cell_size: float = 1.0,
    ) -> None:
        self._model = WorldModel(history=history, cell_size=cell_size)
        self._view = WorldModelView(self._model)
        self.types = types

    @property
    def view(self) -> WorldModelView:
        """The read-only view to hand to every other module."""
        return self._view

    def apply(self, ops: Iterable[Op]) -> int:
        """Apply ``ops`` in order, atomically w.r.t. readers; return the new version.

        The batch is validated first, so a refused batch writes nothing.

        With ``types`` given, every ``communication`` object written whose
        message kind declares ``becomes`` (:class:`~mapfocus.model.messages.Becomes`)
        brings the object it describes along, right after it in the batch
        (an upsert whose source is the message). An object the declarations
        would refuse (a reported item at no valid point, say) is left out
        rather than refusing the batch: a teammate's bad report must not
        cost the robot the rest of what its radio brought.

        >>> from mapfocus.model.messages import Becomes, Message, as_world_object
        >>> from mapfocus.model.objecttypes import AttributeSpec, MessageType, ObjectType
        >>> said = {a: AttributeSpec(a) for a in ("kind", "sender", "addressee")}
        >>> types = TypeRegistry({"item": ObjectType("item", placement="point"),
        ...                       "communication": ObjectType("communication", said)})
        >>> fields = {"it": AttributeSpec("it", "id"), "at": AttributeSpec("at", "point")}
        >>> types.add_message_type(MessageType("seen", fields, becomes=Becomes("item", "it", "at")))
        >>> wm = WorldModeler(types=types)
        >>> _ = wm.apply([Upsert(as_world_object(Message("seen", "r1", fields={"it": "i-2",
        ...                                                   "at": (1.0, 2.0)}, seq=1)))])
        >>> told = wm.view.snapshot().get("i-2")
        >>> told.type, told.location, told.source
        ('item', Point(1, 2, 0), 'msg:r1#1')
        """
        batch = list(ops)
        model = self._model
        if not batch:  # a scan that saw nothing new: no message to look into, nothing to check
            with model.lock:
                return model.version
        if self.types is not None:
            batch = self._told(batch, self.types)
        with model.lock:
            self._check(batch)
            apply_one = self._apply_one
            for op in batch:
                apply_one(op)
            return model.version

    def process(self, sensor: SensorProcessor, reading: Any, t: float, *,
                retries: int = DEFAULT_RETRIES) -> int:
        """Interpret ``reading`` of ``sensor`` against a snapshot and apply it;
        on a compare-and-set conflict, again against a new snapshot, up to
        ``retries`` more times (then the conflict is raised). Return the new version.

        Each try that conflicts was overtaken by a batch that did get written,
        so the sensors as a whole always make progress.
        """
        for _ in range(retries):
            try:
                return self.apply(sensor.interpret(reading, self._model.snapshot(), t))
            except WriteConflictError:
                continue
        return self.apply(sensor.interpret(reading, self._model.snapshot(), t))

    def _apply_one(self, op: Op) -> None:
        model = self._model
        if op.__class__ is Upsert:  # what sensors write, looked at first (a subclass goes on)
            model._upsert(op.obj)
            return
        if isinstance(op, Insert):
            model._insert(op.obj)
        elif isinstance(op, Update):
            model._update(op.obj)
        elif isinstance(op, Upsert):
            if model._contains(op.obj.id):
                model._update(op.obj)
            else:
                model._insert(op.obj)
        elif isinstance(op, Delete):
            if op.missing_ok and not model._contains(op.object_id):
                return
            model._delete(op.object_id)
        elif isinstance(op, CompareAndSet):  # its condition held: _check saw to it
            model._upsert(op.obj)
        else:
            raise TypeError(f"not a world-model operation: {op!r}")

    @staticmethod
    def _told(batch: list[Op], types: TypeRegistry) -> list[Op]:
        """``batch`` with, after each message that ``becomes`` an object, that object."""
        kinds = types.message_types
        if not any(m.becomes is not None for m in kinds.values()):
            return batch  # the usual case: nothing to look for
        out: list[Op] = []
        for op in batch:
            out.append(op)
            if not isinstance(op, Insert | Upsert | CompareAndSet) \
                    or op.obj.type != "communication":
                continue
            mtype = kinds.get(str(op.obj.attributes.get("kind")))
            if mtype is None or mtype.becomes is None:
                continue
            told = mtype.becomes.object_from(op.obj)
            if told is not None and not types.problems(told):
                out.append(Upsert(told))
        return out

    def _check(self, batch: Sequence[Op]) -> None:
        # Nothing is written while the batch is checked, so the model's dict
        # and the registry's method are looked up once, not per operation.
        present: dict[str, bool] = {}
        known = self._model._objects
        problems_of = None if self.types is None else self.types.problems
        compare = False  # a compare-and-set in the batch: checked after the rest
        for op in batch:
            if op.__class__ is Upsert:  # what sensors write: no existence to check
                obj = op.obj
                if problems_of is not None:
                    problems = problems_of(obj)
                    if problems:
                        raise UnknownTypeError(f"object '{obj.id}': " + "; ".join(problems))
                present[obj.id] = True
                continue
            if isinstance(op, Delete):
                oid = op.object_id
                exists = present.get(oid, oid in known)
                if not exists and not op.missing_ok:
                    raise ObjectNotFoundError(oid)
                present[oid] = False
                continue
            obj = op.obj
            if problems_of is not None:
                problems = problems_of(obj)
                if problems:
                    raise UnknownTypeError(f"object '{obj.id}': " + "; ".join(problems))
            oid = obj.id
            if op.__class__ is CompareAndSet:
                compare = True
            exists = present.get(oid, oid in known)
            if isinstance(op, Update) and not exists:
                raise ObjectNotFoundError(oid)
            if isinstance(op, Insert) and exists:
                raise DuplicateObjectError(f"object '{oid}' is already in the world model")
            present[oid] = True
        if compare:
            _check_compare(batch, known)


def _check_compare(batch: Sequence[Op], known: Mapping[str, WorldObject]) -> None:
    """Refuse ``batch`` if a compare-and-set in it does not find what it expects:
    the model's value as the batch's earlier operations leave it."""
    values: dict[str, WorldObject | None] = {}
    for op in batch:
        if isinstance(op, Delete):
            values[op.object_id] = None
            continue
        oid = op.obj.id
        if isinstance(op, CompareAndSet):
            current = values[oid] if oid in values else known.get(oid)
            if current is not op.expected:
                raise WriteConflictError(
                    f"object '{oid}' changed since it was read (compare-and-set)")
        values[oid] = op.obj
