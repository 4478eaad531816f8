"""Messages between robots: what a communication device sends and receives.

A message has a declared type (``messages:`` in rule files), a sender, an
addressee (a robot id, or None for a broadcast), typed fields and the time
it was sent. Received messages are sensor readings like any other: the
World Modeler turns them into ``communication`` objects located EVERYWHERE
(:func:`as_world_object`), so the Map Focuser and the Selector see them.

>>> m = Message("help_call", sender="r1", fields={"item": "i-3"}, sent_at=2.5, seq=1)
>>> m.broadcast, m.key
(True, 'r1#1')
>>> obj = as_world_object(m)
>>> obj.type, obj.location, obj.attributes["kind"], obj.attributes["addressee"]
('communication', EVERYWHERE, 'help_call', '*')

A message may also tell the receiver what its sender intends (the CB
handshake's messages do): an :class:`Intention`, declared with its type
(``intention:`` in rules/messages.yaml), says what the sender's
``intention`` object becomes when the message arrives.

>>> Intention("carry", concerns="item").concerned(m)
'i-3'

And a message may say what else the receiver's World Modeler makes of it
(``becomes:`` in a ``messages:`` declaration): :class:`Becomes` turns the
communication object into an object of another type -- an item report into
the item, at the position the sender saw it -- so that one robot puts what it
saw into another's world model without code. The World Modeler applies it
to every message it receives, whatever the world
(:meth:`mapfocus.model.modeler.WorldModeler.apply`).

>>> report = Message("item_report", "r1", "r2", {"item": "i-7", "position": (2.0, 3.0)},
...                  sent_at=4.0, seq=9)
>>> told = Becomes("item", id="item", at="position").object_from(as_world_object(report))
>>> told.id, told.type, told.location, told.source, told.timestamp
('i-7', 'item', Point(2, 3, 0), 'msg:r1#9', 4.0)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Final, Literal, TypeAlias, get_args

from mapfocus.diagnostics import Mark
from mapfocus.model.space import EVERYWHERE, Location, Point
from mapfocus.model.worldobject import WorldObject

__all__ = [
    "BROADCAST",
    "END_OF_INTENTION",
    "SUPPORT_STEPS",
    "Becomes",
    "Intention",
    "Message",
    "SupportStep",
    "as_world_object",
]

BROADCAST = "*"

SupportStep: TypeAlias = Literal["opens", "declares", "ends"]
#: What a message does in the simulator's carry rule (``support:`` in a
#: ``messages:`` declaration, :mod:`mapfocus.sim.support`): name a supporter
#: of an item, declare one's support, or end it. The scenario's ``task:`` may
#: name other kinds; which kinds these are is data, never code.
SUPPORT_STEPS: Final[tuple[SupportStep, ...]] = get_args(SupportStep)


@dataclass(frozen=True)
class Message:
    """One message; ``seq`` numbers the sender's messages (its id with the sender)."""

    kind: str
    sender: str
    addressee: str | None = None
    fields: Mapping[str, Any] = field(default_factory=dict)
    sent_at: float = 0.0
    seq: int = 0

    @property
    def broadcast(self) -> bool:
        return self.addressee is None or self.addressee == BROADCAST

    @property
    def key(self) -> str:
        """A unique id of the message: sender and sequence number."""
        return f"{self.sender}#{self.seq}"

    def is_for(self, robot_id: str) -> bool:
        return self.broadcast or self.addressee == robot_id


def as_world_object(message: Message) -> WorldObject:
    """The world-model object a received message becomes (Communication@EveryWhere).

    Its attributes are the message's fields plus ``kind``, ``sender`` and
    ``addressee`` (``*`` for a broadcast).
    """
    attrs = dict(message.fields)
    attrs.update(kind=message.kind, sender=message.sender,
                 addressee=BROADCAST if message.broadcast else message.addressee)
    return WorldObject(f"msg:{message.key}", "communication", EVERYWHERE, attrs,
                       timestamp=message.sent_at, source=f"robot:{message.sender}")


@dataclass(frozen=True)
class Intention:
    """What a received message tells of its sender's intention.

    ``kind`` is what the sender intends (``carry``, ``support``, ``lead``),
    about the object or robot that ``concerns`` names: a field of the message,
    or ``addressee`` (the robot it is sent to). ``kind`` None
    (:data:`END_OF_INTENTION`): the sender intends nothing any more.

    >>> ask = Message("answer_yes", "r2", "r1", {"call": "r1/1"})
    >>> Intention("support").concerned(ask), END_OF_INTENTION.ends
    ('r1', True)
    """

    kind: str | None
    concerns: str = "addressee"

    @property
    def ends(self) -> bool:
        """Whether the message ends its sender's intention."""
        return self.kind is None

    def concerned(self, message: Message) -> Any:
        """What the intention is about, read off ``message``."""
        if self.concerns == "addressee":
            return message.addressee
        return message.fields.get(self.concerns)


#: Declared as ``intention: end``: the message withdraws its sender's intention.
END_OF_INTENTION: Final = Intention(None)


@dataclass(frozen=True)
class Becomes:
    """What a received message becomes in the receiver's world model, besides
    its communication object (``becomes: {type: item, id: item, at: position}``).

    ``type`` is the object type to insert or update; ``id`` names the field
    whose value is the object's id; ``at`` the field whose value (a point) is
    where the object is, or None: located EVERYWHERE. The object's source is
    the message (its communication object's id, ``msg:<sender>#<seq>``) and
    its timestamp the time the message was sent. ``mark`` is where the
    declaration was written (for diagnostics; not part of equality).
    """

    type: str
    id: str
    at: str | None = None
    mark: Mark | None = field(default=None, compare=False)

    def object_from(self, message: WorldObject) -> WorldObject | None:
        """The object a received message's communication object says exists,
        or None when its fields do not name one (no id, or no point where a
        point is declared): a malformed message is still a message, and is
        never a reason to refuse the rest of what the radio brought.

        >>> comm = as_world_object(Message("item_report", "r1", fields={"item": 3}))
        >>> Becomes("item", id="item").object_from(comm) is None
        True
        """
        attrs = message.attributes
        oid = attrs.get(self.id)
        if not isinstance(oid, str) or not oid:
            return None
        location: Location = EVERYWHERE
        if self.at is not None:
            where = attrs.get(self.at)
            if not (isinstance(where, tuple | list) and len(where) in (2, 3) and all(
                    isinstance(c, int | float) and not isinstance(c, bool) for c in where)):
                return None
            location = Point(*(float(c) for c in where))  # a NaN is the type check's
        return WorldObject(oid, self.type, location, timestamp=message.timestamp,
                           source=message.id)
