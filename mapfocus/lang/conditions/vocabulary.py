"""The vocabulary of the condition language: its words, names, static types and codes.

Everything the lexer, parser, checker and compiler must agree on lives here,
so that no stage has its own copy of, say, the reserved words or the fields
of ``me``::

    >>> "where" in KEYWORDS, ME_FIELDS["holding"][:2], kind_type("float"), kind_type("blob")
    (True, ('id', True), 'number', 'any')
    >>> lenient("any"), lenient("number")
    (True, False)

The tables are documented for users in :mod:`mapfocus.lang.conditions`
("Names", "Static types", "Diagnostic codes").
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal, TypeAlias

__all__ = [
    "CODES",
    "COMPARE_OPS",
    "DEFAULT_LIMITS",
    "FUNCTION_KINDS",
    "KEYED_SELECTIONS",
    "KEYWORDS",
    "KIND_TYPES",
    "LITERAL_WORDS",
    "ME_FIELDS",
    "OBJECT_FIELDS",
    "QUANTIFIERS",
    "SELECTIONS",
    "ConditionLimits",
    "DottedBase",
    "Expect",
    "FunctionKind",
    "Problem",
    "QuantifierKind",
    "StaticType",
    "kind_type",
    "lenient",
]

#: The static type of an expression; ``error`` marks one already reported.
StaticType: TypeAlias = Literal["bool", "number", "str", "id", "point", "none", "any", "error"]
FunctionKind: TypeAlias = Literal["number", "str", "id", "bool", "point", "any"]
Expect: TypeAlias = Literal["bool", "number"] | None
QuantifierKind: TypeAlias = Literal["any", "all", "count", "min_distance", "nearest", "argmin",
                                    "argmax"]
DottedBase: TypeAlias = Literal["me", "var", "outer", "msg"]

#: Every diagnostic code a condition can get, and what it means.
CODES: Mapping[str, str] = {
    "cond-syntax": "the text is not an expression of the grammar",
    "cond-depth": "parentheses or operators nest deeper than the limit",
    "cond-too-long": "the text is longer than the length limit",
    "cond-unknown-type": "a quantifier names an object type never declared",
    "cond-unknown-attribute": "me., outer. or a where clause names no such field",
    "cond-unknown-name": "a bare name outside where, or outer at the top",
    "cond-unknown-function": "a call of a function the registry does not hold",
    "cond-unknown-param": "$name is not a declared parameter",
    "cond-unknown-variable": "var.name is not a declared variable",
    "cond-unknown-message-field": "msg.name is not a field of the message a protocol received",
    "cond-type": "operands of the wrong type, or not the bool required",
    "cond-arity": "a call with the wrong number of arguments",
}

#: Reserved words: never a name of a type, field, parameter or function.
KEYWORDS = frozenset({
    "and", "or", "not", "in", "any", "all", "count", "min_distance", "where",
    "true", "false", "none", "inf", "me", "var", "outer", "nearest", "argmin", "argmax",
    "msg",
})
QUANTIFIERS = ("any", "all", "count", "min_distance", "nearest", "argmin", "argmax")
#: The quantifiers that select one object and yield its id (none when none matches).
SELECTIONS = ("nearest", "argmin", "argmax")
#: The selections that rank candidates by a key expression: ``argmin(T [where E], KEY)``.
KEYED_SELECTIONS = ("argmin", "argmax")

#: Fields of a candidate object inside ``where``: (type, may be none, doc).
OBJECT_FIELDS: Mapping[str, tuple[StaticType, bool, str]] = {
    "id": ("id", False, "the object's id"),
    "type": ("str", False, "the object's type name"),
    "x": ("number", True, "x coordinate (none when located EVERYWHERE)"),
    "y": ("number", True, "y coordinate (none when located EVERYWHERE)"),
    "z": ("number", True, "z coordinate (none when located EVERYWHERE)"),
    "distance": ("number", False, "2D distance to me (inf when located EVERYWHERE)"),
    "age": ("number", False, "seconds since it was sensed or told"),
    "source": ("str", False, "'sensor:<name>' or 'robot:<id>'"),
    "everywhere": ("bool", False, "located EVERYWHERE"),
    "at": ("point", True, "where it is, as a point (none when located EVERYWHERE)"),
}
#: Fields of ``me``: (type, may be none, doc).
ME_FIELDS: Mapping[str, tuple[StaticType, bool, str]] = {
    "id": ("id", False, "my robot id"),
    "x": ("number", False, "my x coordinate"),
    "y": ("number", False, "my y coordinate"),
    "z": ("number", False, "my z coordinate"),
    "heading": ("number", False, "my heading in radians"),
    "time": ("number", False, "my clock, in seconds"),
    "holding": ("id", True, "the item I hold, or none"),
    "partner": ("id", True, "my partner in a cooperative behaviour, or none"),
    "behaviour": ("str", True, "the behaviour I run, or none"),
}
#: How declared attribute, parameter and variable kinds read (unknown kinds: any).
KIND_TYPES: Mapping[str, StaticType] = {
    "str": "str", "type": "str", "message": "str", "int": "number", "float": "number",
    "number": "number", "bool": "bool", "id": "id", "point": "point", "any": "any",
}
#: The kinds a registered function's parameters and result may have.
FUNCTION_KINDS: tuple[FunctionKind, ...] = ("number", "str", "id", "bool", "point", "any")


@dataclass(frozen=True)
class ConditionLimits:
    """Bounds on what one condition may cost to compile and to evaluate.

    ``max_depth`` bounds nested parentheses and operator chains (the parser,
    checker and closures recurse that deep, far below Python's stack limit).
    Text beyond ``16 * max_length`` is not even parsed.
    """

    max_length: int = 2000
    max_depth: int = 64


DEFAULT_LIMITS = ConditionLimits()


@dataclass(frozen=True)
class Problem:
    """A mistake at character ``pos`` of a condition's text, before it is placed
    in a file (:func:`~mapfocus.lang.conditions.locations.mark_at` does that).

    ``code`` is one of :data:`CODES`; ``hint`` says how to fix it, if we know.
    """

    pos: int
    code: str
    message: str
    hint: str | None = None


#: The comparison operators (they do not chain).
COMPARE_OPS = ("<", "<=", ">", ">=", "==", "!=")
#: The reserved words that are literals, and their values.
LITERAL_WORDS: Mapping[str, float | bool | None] = {
    "true": True, "false": False, "none": None, "inf": math.inf,
}


def kind_type(kind: str) -> StaticType:
    """The static type a declared kind reads as (see :data:`KIND_TYPES`)."""
    return KIND_TYPES.get(kind, "any")


def lenient(t: StaticType) -> bool:
    """Types that pass every check: unknown until run time, or already reported."""
    return t in ("any", "error")

