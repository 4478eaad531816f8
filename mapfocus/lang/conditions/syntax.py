"""The syntax tree of a condition, as the parser builds it.

Nodes are frozen dataclasses that know where they are in the text: ``pos``
is the character a diagnostic about the node points at, ``start`` its first
character. Each node also knows its ``height``, so that the parser can
refuse a tree deeper than :attr:`~mapfocus.lang.conditions.vocabulary.ConditionLimits.max_depth`
before the recursive checker and compiler ever see it::

    >>> tree = Binary(7, 0, "+", Name(0, 0, "radius"), Const(9, 9, 1.0))
    >>> [type(k).__name__ for k in tree.children()], tree.height
    (['Name', 'Const'], 2)

(The module is called ``syntax``, not ``ast``: the condition language never
touches Python's own :mod:`ast`, and a test checks that no module of the
package even names it.)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from mapfocus.lang.conditions.vocabulary import DottedBase, QuantifierKind

__all__ = [
    "Binary",
    "BoolOp",
    "Call",
    "Const",
    "Dotted",
    "Expr",
    "InList",
    "Name",
    "ParamRef",
    "Quantifier",
    "Unary",
]

@dataclass(frozen=True, slots=True)
class Expr:
    """A syntax node: ``pos`` is the character a diagnostic about it points
    at (an operator, a name), ``start`` its first character, ``height`` the
    length of its longest chain of sub-expressions."""

    pos: int
    start: int
    height: int = field(init=False, default=1, compare=False, repr=False)

    def children(self) -> tuple[Expr, ...]:
        return ()

    def _set_height(self) -> None:
        kids = self.children()
        object.__setattr__(self, "height", 1 + max((k.height for k in kids), default=0))


@dataclass(frozen=True, slots=True)
class Const(Expr):
    """A literal: a number (a float), a string, ``true``, ``false``, ``none`` or ``inf``."""

    value: float | str | bool | None


@dataclass(frozen=True, slots=True)
class Name(Expr):
    """A bare name: a field or attribute of the candidate object of a ``where``."""

    name: str


@dataclass(frozen=True, slots=True)
class Dotted(Expr):
    """``me.NAME``, ``var.NAME`` or ``outer.NAME``; ``pos`` is at NAME."""

    base: DottedBase
    name: str


@dataclass(frozen=True, slots=True)
class ParamRef(Expr):
    """``$name``: a declared parameter of the behaviour."""

    name: str


@dataclass(frozen=True, slots=True)
class Unary(Expr):
    """``-x`` or ``not x``; ``pos`` is the operator."""

    op: Literal["-", "not"]
    operand: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.operand,)

    def __post_init__(self) -> None:
        self._set_height()


@dataclass(frozen=True, slots=True)
class Binary(Expr):
    """Arithmetic (``+ - * /``) or a comparison; ``pos`` is the operator."""

    op: str
    left: Expr
    right: Expr

    def children(self) -> tuple[Expr, ...]:
        return (self.left, self.right)

    def __post_init__(self) -> None:
        self._set_height()


@dataclass(frozen=True, slots=True)
class BoolOp(Expr):
    """``a and b and c`` (or ``or``), flattened so long chains stay shallow."""

    op: Literal["and", "or"]
    operands: tuple[Expr, ...]

    def children(self) -> tuple[Expr, ...]:
        return self.operands

    def __post_init__(self) -> None:
        self._set_height()


@dataclass(frozen=True, slots=True)
class InList(Expr):
    """``x in [...]`` or ``x not in [...]`` (``negated``), a list of literals."""

    negated: bool
    operand: Expr
    items: tuple[Const, ...]

    def children(self) -> tuple[Expr, ...]:
        return (self.operand, *self.items)

    def __post_init__(self) -> None:
        self._set_height()


@dataclass(frozen=True, slots=True)
class Call(Expr):
    """``name(arg, ...)``: a call of a registered function; ``pos`` is the name."""

    name: str
    args: tuple[Expr, ...]

    def children(self) -> tuple[Expr, ...]:
        return self.args

    def __post_init__(self) -> None:
        self._set_height()


@dataclass(frozen=True, slots=True)
class Quantifier(Expr):
    """``any|all|count|min_distance|nearest TYPE [where E]``, or a keyed selection
    ``argmin|argmax(TYPE [where E], KEY)`` (``key``, read per candidate);
    ``pos`` is at TYPE. A selection written as a call may read a ``field`` of
    the object it selects, ``nearest(item where ...).at`` (at ``field_pos``)."""

    kind: QuantifierKind
    type_name: str
    where: Expr | None
    key: Expr | None = None
    field: str | None = None
    field_pos: int = -1

    def children(self) -> tuple[Expr, ...]:
        return tuple(k for k in (self.where, self.key) if k is not None)

    def __post_init__(self) -> None:
        self._set_height()

