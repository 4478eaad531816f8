"""The task rule's bookkeeping: who has explicitly declared support for whom.

Robots need help to move an item (section 4 of the paper: two robots carry
one): the holder may carry it only while enough mates that *explicitly
communicated* their support follow it. The simulator, which carries every
message, reads the declarations off the air rather than trusting the robots.
Which messages count is the scenario's carry rule
(:class:`~mapfocus.lang.scenario.TaskSpec`); by default those whose
declaration says so (``support: opens|declares|ends`` in ``messages:``; for
the shipped handshake, ``rules/messages.yaml``):

1. the holder ``H`` *names* a supporter ``S`` for its call ``C`` about item
   ``X`` (``opened_by``, by default the ``confirm``: a message with
   ``call: C`` and ``concerns: X``, delivered to ``S``, its addressee);
2. ``S`` then *declares* its support by a message of its own to ``H`` on
   call ``C`` (``declared_by``, by default the ``heartbeat``: "I am still
   with you"), sent on the radio, where the other robots could hear it too;
3. the declaration stands until a message of ``ended_by`` (by default the
   ``release``) on ``C``: from ``S``, or from ``H`` to ``S`` (to everyone,
   if broadcast) -- or until ``H`` no longer holds ``X``.

An item is *supported* when at least ``supporters`` robots with a standing
declaration for it are within the support radius of it; :class:`SupportLedger`
answers who has declared, the world measures the distances.

>>> from mapfocus.model.messages import Message
>>> ledger = SupportLedger(opened_by="confirm", declared_by="heartbeat", ended_by=("release",))
>>> ledger.delivered("r1", Message("confirm", "r0", "r1", {"call": "r0/1", "concerns": "i3"}))
>>> ledger.declared("i3")
[]
>>> ledger.sent(Message("heartbeat", "r1", "r0", {"call": "r0/1"}))
>>> ledger.declared("i3")
['r1']
>>> ledger.sent(Message("release", "r0", "r1", {"call": "r0/1"}))
>>> ledger.declared("i3")
[]

The messages are the scenario's to choose, as long as its rule files declare
them (``mapfocus validate`` checks it):

>>> ledger = SupportLedger(opened_by="enlist", declared_by="with_you", ended_by=("bye",))
>>> ledger.delivered("r2", Message("enlist", "r0", "r2", {"call": "c", "concerns": "i3"}))
>>> ledger.sent(Message("heartbeat", "r2", "r0", {"call": "c"}))  # not this rule's
>>> ledger.declared("i3")
[]
>>> ledger.sent(Message("with_you", "r2", "r0", {"call": "c"}))
>>> ledger.declared("i3")
['r2']
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from mapfocus.lang.rules import package_messages
from mapfocus.lang.scenario import TaskSpec
from mapfocus.model.messages import Message

__all__ = ["SupportLedger", "carry_rule_kinds"]


def carry_rule_kinds(task: TaskSpec) -> dict[str, Any]:
    """The message kinds of ``task``'s carry rule; a kind it leaves out (a
    scenario made in code: a loaded one has them filled in from its team's
    declarations) is the package's, whose declaration says ``support:`` so.

    >>> carry_rule_kinds(TaskSpec())
    {'opened_by': 'confirm', 'declared_by': 'heartbeat', 'ended_by': ('release',)}
    """
    declared = package_messages().message_types

    def the(step: str) -> tuple[str, ...]:
        return tuple(sorted(k for k, m in declared.items() if m.support == step))

    opens, declares = the("opens"), the("declares")
    return {"opened_by": task.opened_by or (opens[0] if opens else None),
            "declared_by": task.declared_by or (declares[0] if declares else None),
            "ended_by": task.ended_by if task.ended_by is not None else the("ends")}


@dataclass
class _Pact:
    holder: str
    supporter: str
    item: str
    declared: bool = False


class SupportLedger:
    """Named supporters by call id, and which of them have declared.

    ``opened_by``, ``declared_by`` and ``ended_by`` are message kinds (the
    scenario fills them in from the declarations' ``support:``); None: no
    message does that (with ``opened_by`` None nobody is ever a supporter).
    """

    def __init__(self, *, opened_by: str | None = None, declared_by: str | None = None,
                 ended_by: Iterable[str] | None = None) -> None:
        self.opened_by, self.declared_by = opened_by, declared_by
        self.ended_by = frozenset(ended_by or ())
        # call id -> supporter -> pact; a call may name several supporters.
        self._pacts: dict[str, dict[str, _Pact]] = {}

    def delivered(self, receiver: str, msg: Message) -> None:
        """A message reached ``receiver``: an ``opened_by`` addressed to it
        names it a supporter (anew: a repeated one must be declared again)."""
        call, item = msg.fields.get("call"), msg.fields.get("concerns")
        if msg.kind == self.opened_by and receiver == msg.addressee and call and item:
            self._pacts.setdefault(str(call), {})[receiver] = _Pact(msg.sender, receiver,
                                                                    str(item))

    def sent(self, msg: Message) -> None:
        """A message went on the air: declarations and ends."""
        call = str(msg.fields.get("call"))
        pacts = self._pacts.get(call)
        if pacts is None:
            return
        if msg.kind in self.ended_by:
            for pact in list(pacts.values()):
                if msg.sender == pact.supporter or (msg.sender == pact.holder and (
                        msg.addressee in (None, pact.supporter))):
                    del pacts[pact.supporter]
            if not pacts:
                del self._pacts[call]
        elif msg.kind == self.declared_by:
            declaring = pacts.get(msg.sender)
            if declaring is not None and msg.addressee == declaring.holder:
                declaring.declared = True

    def declared(self, item: str, holder: str | None = None) -> list[str]:
        """Robots with a standing declaration of support for ``item`` (by
        ``holder``, if given), by id."""
        return sorted({p.supporter for pacts in self._pacts.values() for p in pacts.values()
                       if p.declared and p.item == item and holder in (None, p.holder)})

    def drop_item(self, item: str) -> None:
        """``item`` was delivered: its pacts are over."""
        for call in list(self._pacts):
            pacts = self._pacts[call]
            for supporter in [s for s, p in pacts.items() if p.item == item]:
                del pacts[supporter]
            if not pacts:
                del self._pacts[call]
