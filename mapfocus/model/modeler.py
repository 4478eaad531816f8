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

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, TypeAlias, runtime_checkable

from mapfocus.errors import DuplicateObjectError, ObjectNotFoundError, UnknownTypeError
from mapfocus.model.objecttypes import TypeRegistry
from mapfocus.model.worldmodel import DEFAULT_HISTORY, Snapshot, WorldModel, WorldModelView
from mapfocus.model.worldobject import WorldObject

__all__ = ["Delete", "Insert", "Op", "SensorProcessor", "Update", "Upsert", "WorldModeler"]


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


Op: TypeAlias = Insert | Update | Upsert | Delete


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

    def process(self, sensor: SensorProcessor, reading: Any, t: float) -> int:
        """Interpret ``reading`` of ``sensor`` against a snapshot and apply it."""
        ops = sensor.interpret(reading, self._model.snapshot(), t)
        return self.apply(ops)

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
            if not isinstance(op, Insert | Upsert) or op.obj.type != "communication":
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
            exists = present.get(oid, oid in known)
            if isinstance(op, Update) and not exists:
                raise ObjectNotFoundError(oid)
            if isinstance(op, Insert) and exists:
                raise DuplicateObjectError(f"object '{oid}' is already in the world model")
            present[oid] = True
