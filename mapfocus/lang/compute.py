"""The cost of deliberation: the kinds of work a robot's mind does, and their prices.

A scenario's ``compute:`` section (:class:`~mapfocus.lang.scenario.ComputeSpec`)
declares a processor ``rate`` (work units per simulated second; none: free
computation, the default) and, in ``costs:``, the units one item of each kind
of work costs:

======================= ===================================================================
kind                    one item is
======================= ===================================================================
``condition``           one condition evaluated: a named condition of the Selector, a
                        behaviour-tree condition leaf, an expression an action
                        evaluates, a protocol transition's guard
``object``              one object examined by a quantifier or a selection (``any``,
                        ``count``, ``nearest`` ..., ``move_to_nearest``), in reference order
``game_evaluation``     one ``(player, option)`` utility a game evaluates (``choose:`` and
                        a protocol's offers)
``game_comparison``     one comparison of the game's algorithm (its sort and its scan)
``message``             one message the World Modeler takes in (a radio reading)
``focus_object``        one world-model object the Map Focuser evaluates, per pass
======================= ===================================================================

Every default is 1 unit: one unit is "one elementary look at one thing",
and the kinds are priced alike so that the rate alone sets how heavy
deliberation is (docs/experiments.md, "Cost of deliberation", says why).

:class:`Work` tallies items by kind; :meth:`ComputeCosts.price` turns a tally
into units. Counting is done from the meaning -- what evaluating in reference
order examines -- never from what an engine happens to evaluate, so the fast
and the reference engines charge the same.

>>> costs = ComputeCosts(object=0.5)
>>> w = Work(conditions=2, objects=10, messages=1)
>>> costs.price(w), w.as_dict()["object"]
(8.0, 10)
>>> ComputeCosts.from_mapping({"focus_object": 2}).focus_object
2.0
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Final

from mapfocus.diagnostics import did_you_mean
from mapfocus.lang.conditions import WorkCounter

__all__ = [
    "DEFAULT_COSTS",
    "SCHEDULES",
    "WORK_KINDS",
    "ComputeCosts",
    "Work",
    "check_cost",
]

#: The kinds of work, in the order summaries list them.
WORK_KINDS: Final[tuple[str, ...]] = ("condition", "object", "game_evaluation",
                                      "game_comparison", "message", "focus_object")

#: Each kind's attribute of :class:`Work` (a counter's field names are plural).
_FIELDS: Final[dict[str, str]] = {
    "condition": "conditions", "object": "objects", "game_evaluation": "evaluations",
    "game_comparison": "comparisons", "message": "messages", "focus_object": "focus_objects"}


#: How a robot's processor splits its capacity when the background work and
#: the decision in the making together want more than it has
#: (:class:`~mapfocus.robot.compute.Processor`): ``shared`` -- two threads of
#: equal priority, each getting at least half (the default); ``priority`` --
#: the background first, the decision what is left (it may starve).
SCHEDULES: Final[tuple[str, ...]] = ("shared", "priority")


@dataclass
class Work(WorkCounter):
    """A tally of work items by kind (a :class:`~mapfocus.lang.conditions.WorkCounter`,
    so a condition charges its ``conditions`` and ``objects`` straight into it).

    >>> w = Work(); w.add(Work(objects=3, evaluations=2)); w.total
    5
    """

    evaluations: int = 0
    comparisons: int = 0
    messages: int = 0
    focus_objects: int = 0

    @property
    def total(self) -> int:
        """Items of every kind, each counted once (what ``Decision.work`` counts)."""
        return sum(self.counts())

    def counts(self) -> tuple[int, ...]:
        """The items of each kind, in :data:`WORK_KINDS` order."""
        return (self.conditions, self.objects, self.evaluations, self.comparisons,
                self.messages, self.focus_objects)

    def add(self, other: Work) -> None:
        """Add ``other``'s items to this tally."""
        self.conditions += other.conditions
        self.objects += other.objects
        self.evaluations += other.evaluations
        self.comparisons += other.comparisons
        self.messages += other.messages
        self.focus_objects += other.focus_objects

    def copy(self) -> Work:
        return dataclasses.replace(self)

    def minus(self, other: Work) -> Work:
        """The items counted since the tally was ``other`` (a copy taken earlier)."""
        return Work(*(a - b for a, b in zip(self.counts(), other.counts(), strict=True)))

    def as_dict(self) -> dict[str, int]:
        """``{kind: items}`` for every kind of :data:`WORK_KINDS`."""
        return dict(zip(WORK_KINDS, self.counts(), strict=True))


@dataclass(frozen=True)
class ComputeCosts:
    """The units one item of each kind of work costs (see the module's table)."""

    condition: float = 1.0
    object: float = 1.0
    game_evaluation: float = 1.0
    game_comparison: float = 1.0
    message: float = 1.0
    focus_object: float = 1.0

    def price(self, work: Work) -> float:
        """The units ``work`` costs."""
        return (self.condition * work.conditions + self.object * work.objects
                + self.game_evaluation * work.evaluations
                + self.game_comparison * work.comparisons
                + self.message * work.messages + self.focus_object * work.focus_objects)

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in WORK_KINDS}

    @classmethod
    def from_mapping(cls, values: Mapping[str, float]) -> ComputeCosts:
        """Costs from ``{kind: units}`` (kinds left out keep their defaults);
        ``ValueError`` for an unknown kind or a cost that is not a finite
        number >= 0."""
        for kind, value in values.items():
            check_cost(kind, value)
        return cls(**{k: float(v) for k, v in values.items()})

    def replaced(self, values: Mapping[str, float]) -> ComputeCosts:
        """A copy with the costs in ``values`` changed (checked as in :meth:`from_mapping`)."""
        for kind, value in values.items():
            check_cost(kind, value)
        return dataclasses.replace(self, **{k: float(v) for k, v in values.items()})


def check_cost(kind: str, value: object) -> None:
    """``ValueError`` unless ``kind`` is a kind of work and ``value`` a finite number >= 0."""
    if kind not in _FIELDS:
        hint = did_you_mean(kind, list(WORK_KINDS)) or f"kinds: {', '.join(WORK_KINDS)}"
        raise ValueError(f"compute cost {kind!r}: no such kind of work ({hint})")
    if isinstance(value, bool) or not isinstance(value, int | float) or not (
            math.isfinite(value) and value >= 0):
        raise ValueError(f"compute cost {kind}={value!r}: expected a finite number >= 0")


#: The costs of every kind when the file says nothing.
DEFAULT_COSTS: Final = ComputeCosts()
