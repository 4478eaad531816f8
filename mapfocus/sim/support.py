"""The task rule's bookkeeping: who has explicitly declared support for whom.

Two robots are needed to move an item (section 4 of the paper): the holder
may carry it only while a mate that *explicitly communicated* its support
follows it. The simulator, which carries every message, reads the
declarations off the air rather than trusting the robots:

1. the holder ``H`` confirms a volunteer ``S`` for its call ``C`` about item
   ``X`` (a ``confirm`` with ``concerns: X``, delivered to ``S``);
2. ``S`` then declares its support by a message of its own to ``H`` on call
   ``C`` (a ``heartbeat``: "I am still with you");
3. the declaration stands until either sends ``release`` on ``C`` (or ``H``
   no longer holds ``X``).

An item is *supported* when a robot with a standing declaration for it is
within the support radius of it; :class:`SupportLedger` answers who.

>>> from mapfocus.model.messages import Message
>>> ledger = SupportLedger()
>>> ledger.delivered("r1", Message("confirm", "r0", "r1", {"call": "r0/1", "concerns": "i3"}))
>>> ledger.declared("i3")
[]
>>> ledger.sent(Message("heartbeat", "r1", "r0", {"call": "r0/1"}))
>>> ledger.declared("i3")
['r1']
>>> ledger.sent(Message("release", "r0", "r1", {"call": "r0/1"}))
>>> ledger.declared("i3")
[]
"""

from __future__ import annotations

from dataclasses import dataclass

from mapfocus.model.messages import Message
from mapfocus.robot.protocol import CONFIRM, HEARTBEAT, RELEASE

__all__ = ["SupportLedger"]


@dataclass
class _Pact:
    holder: str
    supporter: str
    item: str
    declared: bool = False


class SupportLedger:
    """Confirmed partnerships by call id, and which have been declared."""

    def __init__(self) -> None:
        self._pacts: dict[str, _Pact] = {}

    def delivered(self, receiver: str, msg: Message) -> None:
        """A message reached ``receiver``: a confirm opens a pact."""
        call, item = msg.fields.get("call"), msg.fields.get("concerns")
        if msg.kind == CONFIRM and receiver == msg.addressee and call and item:
            self._pacts[str(call)] = _Pact(msg.sender, receiver, str(item))

    def sent(self, msg: Message) -> None:
        """A message went on the air: declarations and releases."""
        pact = self._pacts.get(str(msg.fields.get("call")))
        if pact is None or msg.sender not in (pact.holder, pact.supporter):
            return
        if msg.kind == RELEASE:
            del self._pacts[str(msg.fields["call"])]
        elif msg.kind == HEARTBEAT and msg.sender == pact.supporter \
                and msg.addressee == pact.holder:
            pact.declared = True

    def declared(self, item: str, holder: str | None = None) -> list[str]:
        """Robots with a standing declaration of support for ``item`` (by
        ``holder``, if given), by id."""
        return sorted(p.supporter for p in self._pacts.values()
                      if p.declared and p.item == item and holder in (None, p.holder))

    def drop_item(self, item: str) -> None:
        """``item`` was delivered: its pacts are over."""
        for call in [c for c, p in self._pacts.items() if p.item == item]:
            del self._pacts[call]
