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
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from mapfocus.model.space import EVERYWHERE
from mapfocus.model.worldobject import WorldObject

BROADCAST = "*"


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
