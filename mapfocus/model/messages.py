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
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Final, Literal, TypeAlias, get_args

from mapfocus.model.space import EVERYWHERE
from mapfocus.model.worldobject import WorldObject

__all__ = [
    "BROADCAST",
    "END_OF_INTENTION",
    "HANDSHAKE_STEPS",
    "HandshakeStep",
    "Intention",
    "Message",
    "as_world_object",
]

BROADCAST = "*"

HandshakeStep: TypeAlias = Literal[
    "call", "accept", "refuse", "confirm", "dismiss", "release", "heartbeat"]
#: The steps of the recruitment handshake (mapfocus.robot.protocol): a call
#: for help, a volunteer's yes or no, the caller's confirm or dismissal, a
#: partner's release and heartbeat. Which message kind is each step is data
#: (``handshake:`` in rules/messages.yaml), not code.
HANDSHAKE_STEPS: Final[tuple[HandshakeStep, ...]] = get_args(HandshakeStep)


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
