"""The tree specification: what a behaviour compiles to before py_trees.

Behaviour files (LLB, HLB, CB) are parsed and checked into these frozen
nodes; :mod:`mapfocus.bt.build` turns a spec into a py_trees tree. Keeping
the spec apart lets the same behaviour be built with py_trees' stock
classes or with their lean subclasses, and be compared tick by tick.

>>> spec = Composite("GET-ITEM", "sequence", memory=True, children=(
...     Leaf("near?", "condition", "any item where distance < 0.3"),
...     Decorator("retry", "retry", Leaf("catch", "action", "catch_item"), param=3),
... ))
>>> [n.name for n in spec.walk()]
['GET-ITEM', 'near?', 'retry', 'catch']
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, TypeAlias

from mapfocus.diagnostics import Mark

__all__ = [
    "COMPOSITES",
    "DECORATORS",
    "DECORATOR_PARAMS",
    "Composite",
    "CompositeKind",
    "Decorator",
    "DecoratorKind",
    "Leaf",
    "LeafKind",
    "Node",
    "ParallelPolicy",
    "SubtreeCall",
    "count_nodes",
]

CompositeKind: TypeAlias = Literal["sequence", "selector", "parallel"]
DecoratorKind: TypeAlias = Literal[
    "inverter",
    "retry",  # param: attempts (failures tolerated before FAILURE), int >= 1
    "repeat",  # param: successes required before SUCCESS, int >= 1
    "timeout",  # param: seconds (robot clock), float > 0
    "one_shot",
    "failure_is_success",
    "failure_is_running",
    "success_is_failure",
    "success_is_running",
    "running_is_failure",
    "running_is_success",
]
LeafKind: TypeAlias = Literal["action", "condition"]
ParallelPolicy: TypeAlias = Literal["success_on_all", "success_on_one"]

COMPOSITES: tuple[CompositeKind, ...] = ("sequence", "selector", "parallel")
DECORATORS: tuple[DecoratorKind, ...] = (
    "inverter", "retry", "repeat", "timeout", "one_shot", "failure_is_success",
    "failure_is_running", "success_is_failure", "success_is_running", "running_is_failure",
    "running_is_success",
)
#: Decorators that take a parameter, and its name in YAML.
DECORATOR_PARAMS: Mapping[str, str] = {"retry": "attempts", "repeat": "times",
                                       "timeout": "seconds"}


@dataclass(frozen=True)
class SubtreeCall:
    """Where an HLB was expanded inline: the behaviour and the arguments it was
    bound to (defaults included).

    Spec nodes carry it in ``call`` (``compare=False``, like ``mark``: equality,
    builds and traces ignore it), so that an exporter can show the HLB as a
    subtree again (:mod:`mapfocus.bt.btcpp`'s ``<SubTree ID>``).

    >>> a = Leaf("W", "action", "wander")
    >>> b = Leaf("W", "action", "wander", call=SubtreeCall("W", {}))
    >>> a == b, b.call.behaviour
    (True, 'W')
    """

    behaviour: str
    args: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Node:
    """Base of spec nodes: a display name and where it was written."""

    name: str

    def walk(self) -> Iterator[Node]:
        """This node and all below it, depth first, in child order."""
        yield self


@dataclass(frozen=True)
class Leaf(Node):
    """An action primitive with parameters, or a condition expression.

    For ``kind == "action"``, ``key`` is the registered primitive's name and
    ``params`` its arguments; for ``"condition"``, ``key`` is the expression.
    """

    kind: LeafKind
    key: str
    params: Mapping[str, Any] = field(default_factory=dict)
    mark: Mark | None = field(default=None, compare=False)
    #: The HLB this node is the root of, when it is one (never compared).
    call: SubtreeCall | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Decorator(Node):
    """A py_trees decorator around one child (``param`` as in DecoratorKind)."""

    kind: DecoratorKind
    child: Node
    param: float | int | None = None
    mark: Mark | None = field(default=None, compare=False)
    #: The HLB this node is the root of, when it is one (never compared).
    call: SubtreeCall | None = field(default=None, compare=False)

    def walk(self) -> Iterator[Node]:
        yield self
        yield from self.child.walk()


@dataclass(frozen=True)
class Composite(Node):
    """Sequence, selector (fallback) or parallel over ``children``.

    ``memory`` applies to sequence and selector; ``policy`` and
    ``synchronise`` to parallel (py_trees' SuccessOnAll / SuccessOnOne).
    """

    kind: CompositeKind
    children: tuple[Node, ...] = ()
    memory: bool = False
    policy: ParallelPolicy = "success_on_all"
    synchronise: bool = True
    mark: Mark | None = field(default=None, compare=False)
    #: The HLB this node is the root of, when it is one (never compared).
    call: SubtreeCall | None = field(default=None, compare=False)

    def walk(self) -> Iterator[Node]:
        yield self
        for child in self.children:
            yield from child.walk()


def count_nodes(spec: Node) -> int:
    """Number of nodes in the spec.

    >>> count_nodes(Composite("s", "sequence", (Leaf("a", "action", "x"),)))
    2
    """
    return sum(1 for _ in spec.walk())
