"""Declarative schemas that check a YAML node tree and report every problem.

A schema describes the shape a document should have; :func:`validate` walks
the nodes from :mod:`mapfocus.lang.yamlsource` against it, returns plain Python
values, and records *every* mismatch as a located diagnostic instead of
stopping at the first (the style of cfgv, which pre-commit uses)::

    >>> from mapfocus.diagnostics import Diagnostics
    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> SENSOR = Map({
    ...     "radius": Field(Float(min=0), required=True, doc="range in metres"),
    ...     "mode": Field(Str(enum=["scan", "track"]), default="scan"),
    ... }, name="sensor")
    >>> sink = Diagnostics()
    >>> validate(load_yaml_text("radius: 2\\n", name="s.yaml"), SENSOR, sink)
    {'radius': 2.0, 'mode': 'scan'}
    >>> node = load_yaml_text("radus: 2\\nmode: scna\\n", name="s.yaml")
    >>> validate(node, SENSOR, sink, key_path="sensor")
    {'mode': INVALID}
    >>> for d in sink.items:
    ...     print(d.mark, d.code, d.key_path, d.hint)
    s.yaml:1:1 unknown-key sensor.radus did you mean 'radius'?
    s.yaml:2:7 enum sensor.mode did you mean 'scan'?
    s.yaml:1:1 missing-key sensor.radius None

Parts that fail come back as :data:`INVALID`, so a caller can use whatever
did validate; a run is valid only if ``diagnostics.has_errors`` stays false.

The module knows nothing about robots or metrics: domain checks plug in
through :class:`Custom`, and :class:`Tagged` picks a variant by a ``type:``
key. Every schema also renders itself as JSON Schema (draft 2020-12) with
:func:`json_schema`, so editors can complete and check the files.

A schema is also a *declaration* that hand-written parsers read. Sections
whose values need context a schema lacks (the behaviour trees, the
Selector) are parsed by code, but that code takes the keys it accepts from
a :class:`Map` with :func:`check_keys`, and :mod:`mapfocus.lang.jsonschemas`
renders the same :class:`Map`: a key added to the declaration is accepted by
``mapfocus validate`` and offered by editors alike. :class:`Ref` names a
schema that contains itself (a tree node holds tree nodes).

Error codes
    =========== ===========================================================
    code        meaning
    =========== ===========================================================
    type        the node has the wrong kind or type (``expected float, ...``)
    unknown-key a mapping key the schema does not declare
    missing-key a required key is absent (reported at the mapping)
    enum        a string outside the allowed set
    pattern     a string that does not match the required pattern
    range       a number below ``min`` or above ``max``
    length      a list shorter than ``min_len`` or longer than ``max_len``
    =========== ===========================================================

:class:`Custom` checks report under codes of their own choosing.
"""

from __future__ import annotations

import copy
import enum
import re
import typing
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Final, Generic, TypeAlias, TypeVar

from mapfocus.diagnostics import Diagnostics, did_you_mean
from mapfocus.lang.yamlsource import MapNode, Node, PlainValue, ScalarNode, SeqNode, to_python

__all__ = [
    "INVALID",
    "MISSING",
    "Any",
    "Bool",
    "Custom",
    "Field",
    "Float",
    "Int",
    "Invalid",
    "JSONSchema",
    "List",
    "Map",
    "MapOf",
    "Null",
    "OneOf",
    "Ref",
    "Schema",
    "Str",
    "Tagged",
    "check_keys",
    "describe_node",
    "json_schema",
    "validate",
]

T_co = TypeVar("T_co", covariant=True)
V_co = TypeVar("V_co", covariant=True)

#: A JSON Schema document as nested plain dicts.
JSONSchema: TypeAlias = dict[str, typing.Any]

JSON_SCHEMA_DIALECT: Final = "https://json-schema.org/draft/2020-12/schema"


class Invalid(enum.Enum):
    """The type of :data:`INVALID`, the stand-in for a value that failed.

    An enum member, so ``value is INVALID`` narrows the type for mypy.
    """

    INVALID = "INVALID"

    def __repr__(self) -> str:
        return "INVALID"


#: Returned in place of any part of a document that did not validate.
INVALID: Final = Invalid.INVALID


class _Missing(enum.Enum):
    MISSING = "MISSING"

    def __repr__(self) -> str:
        return "MISSING"


#: The default of :class:`Field` when a key has no default value.
MISSING: Final = _Missing.MISSING


def validate(
    node: Node, schema: Schema[T_co], diagnostics: Diagnostics, key_path: str = ""
) -> T_co | Invalid:
    """Check ``node`` against ``schema``; return its value, recording every problem.

    ``key_path`` names ``node`` in messages (``focus.item``); nested keys and
    list indices extend it (``focus.item.radius``, ``focus.items[2]``).

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> sink = Diagnostics()
    >>> validate(load_yaml_text("[1, x, 3]"), List(Int()), sink)
    [1, INVALID, 3]
    >>> print(sink.items[0].format())
    <string>:1:5: error[type]: expected int, got str 'x' (at [1])
    """
    return schema.check(node, diagnostics, key_path)


def json_schema(schema: Schema[object], *, title: str | None = None) -> JSONSchema:
    """A complete JSON Schema document (with ``$schema``) for ``schema``.

    >>> doc = json_schema(List(Str()), title="names")
    >>> doc["$schema"]
    'https://json-schema.org/draft/2020-12/schema'
    >>> {k: v for k, v in doc.items() if k != "$schema"}
    {'type': 'array', 'items': {'type': 'string'}, 'title': 'names'}
    """
    out: JSONSchema = {"$schema": JSON_SCHEMA_DIALECT, **schema.to_json_schema()}
    if title is not None:
        out["title"] = title
    return out


def check_keys(node: MapNode, schema: Map, sink: Diagnostics, key_path: str) -> bool:
    """Report each key of ``node`` that ``schema`` does not declare; True if any.

    For a parser that reads a mapping by hand, because its values need
    context a schema lacks, but takes the keys from the declaration that
    :func:`json_schema` renders, so that the two never disagree. The hint
    lists the allowed keys in the order they are declared:

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> ABORT = Map({"mate_lost": Field(Float()), "timeout": Field(Float())})
    >>> sink = Diagnostics()
    >>> check_keys(load_yaml_text("{mate_lost: 5, tiemout: 9, x: 1}"), ABORT, sink, "abort")
    True
    >>> for d in sink.items:
    ...     print(d.mark, d.key_path, d.hint)
    <string>:1:16 abort.tiemout did you mean 'timeout'?
    <string>:1:28 abort.x allowed keys: mate_lost, timeout
    """
    allowed = tuple(schema.fields)
    found = False
    for key, _ in node.items():
        if key in schema.fields:
            continue
        found = True
        where = node.key_node(key)
        hint = did_you_mean(key, allowed) or "allowed keys: " + ", ".join(allowed)
        sink.error(where.mark if where is not None else node.mark, "unknown-key",
                   f"unknown key '{key}'", hint=hint,
                   key_path=f"{key_path}.{key}" if key_path else key)
    return found


class Schema(ABC, Generic[T_co]):
    """What every schema can do: check a node, describe itself, emit JSON Schema."""

    @abstractmethod
    def check(self, node: Node, sink: Diagnostics, key_path: str) -> T_co | Invalid:
        """The value of ``node``, or INVALID; problems go to ``sink``."""

    @abstractmethod
    def describe(self) -> str:
        """A short name of what is expected, for ``expected ...`` messages."""

    @abstractmethod
    def to_json_schema(self) -> JSONSchema:
        """This schema as a JSON Schema fragment (no ``$schema`` key)."""


# -- helpers shared by the schemas ------------------------------------------


def describe_node(node: Node) -> str:
    """What a node holds, in the words of ``got ...`` messages.

    >>> from mapfocus.diagnostics import Mark
    >>> describe_node(ScalarNode(Mark("a"), "abc")), describe_node(ScalarNode(Mark("a"), True))
    ("str 'abc'", 'bool true')
    """
    if isinstance(node, SeqNode):
        return "list"
    if isinstance(node, MapNode):
        return "mapping"
    value = node.value
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"bool {str(value).lower()}"
    text = repr(value)
    if len(text) > 40:  # keep one-line messages one line
        text = text[:37] + "..."
    return f"{type(value).__name__} {text}"


def _child_path(key_path: str, key: str) -> str:
    """``key_path`` extended by a mapping key; odd keys are bracketed to stay readable."""
    if not key or any(c in key for c in ".[]\"' "):
        return f'{key_path}["{key}"]'
    return f"{key_path}.{key}" if key_path else key


def _index_path(key_path: str, index: int) -> str:
    return f"{key_path}[{index}]"


def _where(key_path: str) -> str | None:
    return key_path or None


def _type_error(
    sink: Diagnostics, node: Node, expected: str, key_path: str, hint: str | None = None
) -> Invalid:
    """Report ``expected X, got Y``; returns INVALID so callers can ``return`` it."""
    message = f"expected {expected}, got {describe_node(node)}"
    sink.error(node.mark, "type", message, hint=hint, key_path=_where(key_path))
    return INVALID


# What YAML 1.1 (PyYAML) reads as a number and YAML 1.2, which mapfocus
# follows, as a string: 1_000, 0b101, 017, 1:30 (see mapfocus.lang.yamlsource).
_YAML11_NUMBER: Final = re.compile(
    r"[-+]?(?:0b[01_]+|0x[0-9a-fA-F_]+|[0-9][0-9_]*(?::[0-5]?[0-9])*(?:\.[0-9_]*)?)")


def _yaml11_number_hint(node: Node) -> str | None:
    """A hint for a plain scalar that YAML 1.1 reads as a number and YAML 1.2 not.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> _yaml11_number_hint(load_yaml_text("v: 1_000").get("v"))[:31]
    'numbers are read as in YAML 1.2'
    >>> _yaml11_number_hint(load_yaml_text("v: ten").get("v")) is None
    True
    """
    value = getattr(node, "value", None)
    if not isinstance(value, str) or getattr(node, "style", None) is not None or (
            not _YAML11_NUMBER.fullmatch(value)):
        return None
    return ("numbers are read as in YAML 1.2, where this is a string: write it in plain "
            "decimal digits, with no '_', ':' or leading zero (1000, not 1_000; 90, not 1:30)")


def _scalar_value(node: Node) -> tuple[bool, typing.Any]:
    """``(True, value)`` for a scalar node, ``(False, None)`` for a collection."""
    return (True, node.value) if isinstance(node, ScalarNode) else (False, None)


def _range_text(low: float | None, high: float | None) -> str:
    if low is not None and high is not None:
        return f"between {low} and {high}"
    return f">= {low}" if low is not None else f"<= {high}"


def _check_range(
    value: float, low: float | None, high: float | None, node: Node, sink: Diagnostics, path: str
) -> bool:
    if (low is None or value >= low) and (high is None or value <= high):
        return True
    message = f"expected a number {_range_text(low, high)}, got {value}"
    sink.error(node.mark, "range", message, key_path=_where(path))
    return False


def _bounds(schema: JSONSchema, low: float | None, high: float | None) -> JSONSchema:
    if low is not None:
        schema["minimum"] = low
    if high is not None:
        schema["maximum"] = high
    return schema


# -- scalars ----------------------------------------------------------------


@dataclass(frozen=True)
class Str(Schema[str]):
    """A string, optionally from a fixed set (``enum``) or matching ``pattern``.

    The pattern must match the whole string (``re.fullmatch``). A plain ``12``
    in YAML is an int, so the hint suggests quotes:

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> sink = Diagnostics()
    >>> Str(pattern=r"[a-z_]+").check(load_yaml_text("12"), sink, "name")
    INVALID
    >>> print(sink.items[0].format())
    <string>:1:1: error[type]: expected str, got int 12 (at name); quote it to make it a string
    """

    enum: Sequence[str] | None = None
    pattern: str | None = None

    def __post_init__(self) -> None:
        if self.pattern is not None:
            re.compile(self.pattern)  # fail at import time, not on the first document
        if self.enum is not None:
            object.__setattr__(self, "enum", tuple(self.enum))

    def check(self, node: Node, sink: Diagnostics, key_path: str) -> str | Invalid:
        is_scalar, value = _scalar_value(node)
        if not isinstance(value, str):
            hint = "quote it to make it a string" if is_scalar and value is not None else None
            return _type_error(sink, node, "str", key_path, hint)
        if self.enum is not None and value not in self.enum:
            return self._enum_error(value, node, sink, key_path)
        if self.pattern is not None and re.fullmatch(self.pattern, value) is None:
            message = f"{value!r} does not match the pattern {self.pattern!r}"
            sink.error(node.mark, "pattern", message, key_path=_where(key_path))
            return INVALID
        return value

    def _enum_error(self, value: str, node: Node, sink: Diagnostics, key_path: str) -> Invalid:
        choices = tuple(self.enum or ())
        allowed = ", ".join(repr(c) for c in choices)
        sink.error(
            node.mark,
            "enum",
            f"expected one of {allowed}, got {value!r}",
            hint=did_you_mean(value, choices),
            key_path=_where(key_path),
        )
        return INVALID

    def describe(self) -> str:
        return "str"

    def to_json_schema(self) -> JSONSchema:
        out: JSONSchema = {"type": "string"}
        if self.enum is not None:
            out["enum"] = list(self.enum)
        if self.pattern is not None:
            out["pattern"] = f"^(?:{self.pattern})$"  # JSON Schema patterns search
        return out


@dataclass(frozen=True)
class Int(Schema[int]):
    """An integer within ``[min, max]``; ``true`` is a bool, never an int.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> sink = Diagnostics()
    >>> Int(min=1).check(load_yaml_text("0"), sink, "count")
    INVALID
    >>> print(sink.items[0].format())
    <string>:1:1: error[range]: expected a number >= 1, got 0 (at count)
    """

    min: int | None = None
    max: int | None = None

    def check(self, node: Node, sink: Diagnostics, key_path: str) -> int | Invalid:
        _, value = _scalar_value(node)
        if not isinstance(value, int) or isinstance(value, bool):
            return _type_error(sink, node, "int", key_path, _yaml11_number_hint(node))
        if not _check_range(value, self.min, self.max, node, sink, key_path):
            return INVALID
        return value

    def describe(self) -> str:
        return "int"

    def to_json_schema(self) -> JSONSchema:
        return _bounds({"type": "integer"}, self.min, self.max)


@dataclass(frozen=True)
class Float(Schema[float]):
    """A number within ``[min, max]``, returned as float.

    An int such as ``2`` is accepted (as ``2.0``) unless ``allow_int=False``:

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> sink = Diagnostics()
    >>> Float().check(load_yaml_text("2"), sink, "x"), Float(allow_int=False).check(
    ...     load_yaml_text("2"), sink, "x")
    (2.0, INVALID)

    ``gt`` is an open lower bound, for quantities that must be positive:

    >>> Float(gt=0).check(load_yaml_text("0"), sink, "seconds")
    INVALID
    >>> print(sink.items[-1].message)
    expected a number > 0, got 0
    """

    min: float | None = None
    max: float | None = None
    allow_int: bool = True
    #: An open lower bound: the number must be greater (a duration, a rate).
    gt: float | None = None

    def check(self, node: Node, sink: Diagnostics, key_path: str) -> float | Invalid:
        _, value = _scalar_value(node)
        number_ok = isinstance(value, float) or (self.allow_int and isinstance(value, int))
        if not number_ok or isinstance(value, bool):
            return _type_error(sink, node, "float", key_path, _yaml11_number_hint(node))
        if not _check_range(value, self.min, self.max, node, sink, key_path):
            return INVALID
        if self.gt is not None and not value > self.gt:
            message = f"expected a number > {self.gt}, got {value}"
            sink.error(node.mark, "range", message, key_path=_where(key_path))
            return INVALID
        return float(value)

    def describe(self) -> str:
        return "float"

    def to_json_schema(self) -> JSONSchema:
        out = _bounds({"type": "number"}, self.min, self.max)
        if self.gt is not None:
            out["exclusiveMinimum"] = self.gt
        return out


@dataclass(frozen=True)
class Bool(Schema[bool]):
    """``true`` or ``false`` (the loader already refuses ``yes``/``on``).

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> Bool().check(load_yaml_text("true"), Diagnostics(), "")
    True
    """

    def check(self, node: Node, sink: Diagnostics, key_path: str) -> bool | Invalid:
        _, value = _scalar_value(node)
        if not isinstance(value, bool):
            return _type_error(sink, node, "bool", key_path)
        return value

    def describe(self) -> str:
        return "bool"

    def to_json_schema(self) -> JSONSchema:
        return {"type": "boolean"}


@dataclass(frozen=True)
class NullSchema(Schema[None]):
    """``null``, ``~`` or nothing at all; use the :data:`Null` instance.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> print(Null.check(load_yaml_text("~"), Diagnostics(), ""))
    None
    >>> Null.check(load_yaml_text("0"), Diagnostics(), "")
    INVALID
    """

    def check(self, node: Node, sink: Diagnostics, key_path: str) -> Invalid | None:
        is_scalar, value = _scalar_value(node)
        if not is_scalar or value is not None:
            return _type_error(sink, node, "null", key_path)
        return None

    def describe(self) -> str:
        return "null"

    def to_json_schema(self) -> JSONSchema:
        return {"type": "null"}


@dataclass(frozen=True)
class AnySchema(Schema[PlainValue]):
    """Any value at all, returned as plain Python; use the :data:`Any` instance.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> Any.check(load_yaml_text("{a: [1]}"), Diagnostics(), "")
    {'a': [1]}
    """

    def check(self, node: Node, sink: Diagnostics, key_path: str) -> PlainValue:
        return to_python(node)

    def describe(self) -> str:
        return "any value"

    def to_json_schema(self) -> JSONSchema:
        return {}


#: Accepts only null.
Null: Final = NullSchema()
#: Accepts anything.
Any: Final = AnySchema()


# -- collections ------------------------------------------------------------


@dataclass(frozen=True)
class List(Schema[list[T_co | Invalid]], Generic[T_co]):
    """A sequence whose every item matches ``item``; errors name the index.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> sink = Diagnostics()
    >>> List(Float(), min_len=3).check(load_yaml_text("[1, 2]"), sink, "pose")
    INVALID
    >>> print(sink.items[0].format())
    <string>:1:1: error[length]: expected at least 3 items, got 2 (at pose)
    """

    item: Schema[T_co]
    min_len: int = 0
    max_len: int | None = None

    def check(self, node: Node, sink: Diagnostics, key_path: str) -> list[T_co | Invalid] | Invalid:
        if not isinstance(node, SeqNode):
            return _type_error(sink, node, self.describe(), key_path)
        length_ok = self._check_length(node, sink, key_path)
        values = [
            self.item.check(item, sink, _index_path(key_path, i))
            for i, item in enumerate(node.items)
        ]
        # Items that failed stay in place as INVALID, so indices still match.
        return values if length_ok else INVALID

    def _check_length(self, node: SeqNode, sink: Diagnostics, key_path: str) -> bool:
        count = len(node.items)
        if count < self.min_len:
            message = f"expected at least {self.min_len} items, got {count}"
        elif self.max_len is not None and count > self.max_len:
            message = f"expected at most {self.max_len} items, got {count}"
        else:
            return True
        sink.error(node.mark, "length", message, key_path=_where(key_path))
        return False

    def describe(self) -> str:
        return f"list of {self.item.describe()}"

    def to_json_schema(self) -> JSONSchema:
        out: JSONSchema = {"type": "array", "items": self.item.to_json_schema()}
        if self.min_len:
            out["minItems"] = self.min_len
        if self.max_len is not None:
            out["maxItems"] = self.max_len
        return out


@dataclass(frozen=True)
class MapOf(Schema[dict[str, V_co | Invalid]], Generic[V_co]):
    """A mapping with free-form keys (say, type names), all values alike.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> sink = Diagnostics()
    >>> MapOf(Int(), key=Str(pattern="[a-z]+")).check(load_yaml_text("ab: 1\\nCd: 2"), sink, "n")
    {'ab': 1, 'Cd': INVALID}
    >>> print(sink.items[0].format())
    <string>:2:1: error[pattern]: 'Cd' does not match the pattern '[a-z]+' (at n.Cd)
    """

    value: Schema[V_co]
    key: Schema[str] = field(default_factory=Str)
    #: The fewest entries allowed (a cooperative behaviour has two roles or more).
    min_len: int = 0
    #: The most entries allowed (a metric spec names one metric), or None.
    max_len: int | None = None

    def check(
        self, node: Node, sink: Diagnostics, key_path: str
    ) -> dict[str, V_co | Invalid] | Invalid:
        if not isinstance(node, MapNode):
            return _type_error(sink, node, self.describe(), key_path)
        if len(node.entries) < self.min_len:
            message = f"expected at least {self.min_len} entries, got {len(node.entries)}"
            sink.error(node.mark, "length", message, key_path=_where(key_path))
            return INVALID
        if self.max_len is not None and len(node.entries) > self.max_len:
            message = f"expected at most {self.max_len} entries, got {len(node.entries)}"
            sink.error(node.mark, "length", message, key_path=_where(key_path))
            return INVALID
        out: dict[str, V_co | Invalid] = {}
        for key_node, value_node in node.entries:
            key = str(key_node.value)
            path = _child_path(key_path, key)
            key_ok = self.key.check(key_node, sink, path) is not INVALID
            value = self.value.check(value_node, sink, path)
            out[key] = value if key_ok else INVALID
        return out

    def describe(self) -> str:
        return f"mapping of {self.key.describe()} to {self.value.describe()}"

    def to_json_schema(self) -> JSONSchema:
        out: JSONSchema = {"type": "object", "additionalProperties": self.value.to_json_schema()}
        names = {k: v for k, v in self.key.to_json_schema().items() if k != "type"}
        if names:
            out["propertyNames"] = names
        if self.min_len:
            out["minProperties"] = self.min_len
        if self.max_len is not None:
            out["maxProperties"] = self.max_len
        return out


@dataclass(frozen=True)
class Field:
    """One key of a :class:`Map`: its schema, whether it must appear, its default.

    ``doc`` becomes the key's ``description`` in JSON Schema. The default is
    deep-copied into each result, so a list default is never shared.

    >>> Field(Int(), default=3).required
    False
    """

    schema: Schema[typing.Any]
    required: bool = False
    default: typing.Any = MISSING
    doc: str = ""

    def __post_init__(self) -> None:
        if self.required and self.default is not MISSING:
            raise ValueError("a required field cannot have a default")

    def to_json_schema(self) -> JSONSchema:
        out = self.schema.to_json_schema()
        if self.doc:
            out["description"] = self.doc
        if self.default is not MISSING:
            out["default"] = copy.deepcopy(self.default)
        return out


@dataclass(frozen=True)
class Map(Schema[dict[str, typing.Any]]):
    """A mapping with a fixed set of keys, each described by a :class:`Field`.

    Unknown keys are errors (with a did-you-mean hint) unless ``extra=True``,
    which passes them through as plain values. ``name`` names the mapping in
    messages and becomes the JSON Schema ``title``; ``doc`` its description.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> sink = Diagnostics()
    >>> POINT = Map({"x": Field(Float(), required=True), "y": Field(Float(), required=True)},
    ...             name="point")
    >>> POINT.check(load_yaml_text("[1, 2]"), sink, "goal")
    INVALID
    >>> print(sink.items[0].format())
    <string>:1:1: error[type]: expected point, got list (at goal)
    """

    fields: Mapping[str, Field]
    extra: bool = False
    name: str = "mapping"
    doc: str = ""

    def check(
        self, node: Node, sink: Diagnostics, key_path: str
    ) -> dict[str, typing.Any] | Invalid:
        if not isinstance(node, MapNode):
            return _type_error(sink, node, self.describe(), key_path)
        return self.check_entries(node, sink, key_path)

    def check_entries(
        self, node: MapNode, sink: Diagnostics, key_path: str, skip: str | None = None
    ) -> dict[str, typing.Any]:
        """Check each key of ``node`` except ``skip`` (used by :class:`Tagged`)."""
        out: dict[str, typing.Any] = {}
        for key, value_node in node.items():
            if key == skip:
                continue
            spec = self.fields.get(key)
            path = _child_path(key_path, key)
            if spec is not None:
                out[key] = spec.schema.check(value_node, sink, path)
            elif self.extra:
                out[key] = to_python(value_node)
            else:
                self._unknown_key(node, key, path, sink, skip)
        self._fill_missing(node, out, sink, key_path)
        return out

    def _unknown_key(
        self, node: MapNode, key: str, path: str, sink: Diagnostics, skip: str | None
    ) -> None:
        allowed = [*self.fields, *([skip] if skip else [])]
        hint = did_you_mean(key, allowed)
        if hint is None and allowed:
            hint = "allowed keys: " + ", ".join(sorted(allowed))
        where = node.key_node(key)
        mark = where.mark if where is not None else node.mark
        sink.error(mark, "unknown-key", f"unknown key '{key}'", hint=hint, key_path=path)

    def _fill_missing(
        self, node: MapNode, out: dict[str, typing.Any], sink: Diagnostics, key_path: str
    ) -> None:
        for key, spec in self.fields.items():
            if key in node:
                continue
            if spec.required:
                path = _child_path(key_path, key)
                message = f"missing required key '{key}'"
                sink.error(node.mark, "missing-key", message, key_path=path)
            elif spec.default is not MISSING:
                out[key] = copy.deepcopy(spec.default)

    def describe(self) -> str:
        return self.name

    def to_json_schema(self) -> JSONSchema:
        out: JSONSchema = {"type": "object"}
        if self.name != "mapping":
            out["title"] = self.name
        if self.doc:
            out["description"] = self.doc
        out["properties"] = {key: spec.to_json_schema() for key, spec in self.fields.items()}
        required = [key for key, spec in self.fields.items() if spec.required]
        if required:
            out["required"] = required
        out["additionalProperties"] = self.extra
        return out


# -- combinators ------------------------------------------------------------


class OneOf(Schema[typing.Any]):
    """The first of several schemas that accepts the node.

    When none does, the report stays useful: if every alternative failed on
    the node's type, one ``type`` error lists them all; otherwise the errors
    of the alternative that got furthest (fewest errors) are reported.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> sink = Diagnostics()
    >>> size = OneOf(Float(min=0), List(Float(min=0), min_len=2, max_len=2))
    >>> size.check(load_yaml_text("[1, 2]"), sink, "size")
    [1.0, 2.0]
    >>> size.check(load_yaml_text("big"), sink, "size")
    INVALID
    >>> print(sink.items[0].format())
    <string>:1:1: error[type]: expected float or list of float, got str 'big' (at size)
    """

    def __init__(self, *schemas: Schema[typing.Any], doc: str = "") -> None:
        if not schemas:
            raise ValueError("OneOf needs at least one schema")
        self.schemas: tuple[Schema[typing.Any], ...] = schemas
        self.doc = doc

    def __repr__(self) -> str:
        return f"OneOf{self.schemas!r}"

    def check(self, node: Node, sink: Diagnostics, key_path: str) -> typing.Any:
        trials: list[Diagnostics] = []
        for schema in self.schemas:
            trial = Diagnostics(cap=sink.cap)
            value = schema.check(node, trial, key_path)
            if not trial.has_errors:
                sink.extend(trial.items)  # keep any warnings of the winner
                return value
            trials.append(trial)
        closest = self._closest(trials, key_path)
        if closest is None:
            return _type_error(sink, node, self.describe(), key_path)
        sink.extend(closest.items)
        return INVALID

    @staticmethod
    def _closest(trials: list[Diagnostics], key_path: str) -> Diagnostics | None:
        """The trial that got past the type check with fewest errors, if any."""

        def type_mismatch(trial: Diagnostics) -> bool:
            # A lone type error at this very path: the alternative never got started.
            first = trial.items[0]
            return len(trial.items) == 1 and first.code == "type" and first.key_path == here

        here = _where(key_path)

        candidates = [t for t in trials if not type_mismatch(t)]
        return min(candidates, key=lambda t: len(t.items), default=None)

    def describe(self) -> str:
        return " or ".join(schema.describe() for schema in self.schemas)

    def to_json_schema(self) -> JSONSchema:
        # anyOf, not oneOf: the first match wins, overlaps are fine.
        out: JSONSchema = {"anyOf": [schema.to_json_schema() for schema in self.schemas]}
        if self.doc:
            out["description"] = self.doc
        return out


class Ref(Schema[T_co]):
    """A named schema that may contain itself: ``{"$ref": "#/$defs/NAME"}``.

    A tree node holds tree nodes, so its declaration must name the node
    before the node exists: ``target`` is called on first use. A document
    that uses a Ref holds its :meth:`definition` under ``$defs``.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> TREE = Ref("tree", lambda: OneOf(Str(), List(TREE)))
    >>> TREE.check(load_yaml_text("[a, [b, c]]"), Diagnostics(), "")
    ['a', ['b', 'c']]
    >>> TREE.to_json_schema(), TREE.describe()
    ({'$ref': '#/$defs/tree'}, 'tree')
    >>> TREE.definition()
    {'anyOf': [{'type': 'string'}, {'type': 'array', 'items': {'$ref': '#/$defs/tree'}}]}
    """

    def __init__(self, name: str, target: Callable[[], Schema[T_co]]) -> None:
        self.name = name
        self._target = target
        self._resolved: Schema[T_co] | None = None

    def __repr__(self) -> str:
        return f"Ref({self.name!r})"

    @property
    def target(self) -> Schema[T_co]:
        """The schema this names (built on first use, then kept)."""
        if self._resolved is None:
            self._resolved = self._target()
        return self._resolved

    def check(self, node: Node, sink: Diagnostics, key_path: str) -> T_co | Invalid:
        return self.target.check(node, sink, key_path)

    def describe(self) -> str:
        return self.name

    def to_json_schema(self) -> JSONSchema:
        return {"$ref": f"#/$defs/{self.name}"}

    def definition(self) -> JSONSchema:
        """The JSON Schema of the target, for the document's ``$defs``."""
        return self.target.to_json_schema()


@dataclass(frozen=True)
class Tagged(Schema[dict[str, typing.Any]]):
    """A mapping whose ``tag`` key (say ``type``) picks which :class:`Map` applies.

    The variant maps need not declare the tag key; the result includes it.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> shape = Tagged("kind", {
    ...     "circle": Map({"r": Field(Float(), required=True)}),
    ...     "box": Map({"w": Field(Float()), "h": Field(Float())}),
    ... })
    >>> sink = Diagnostics()
    >>> shape.check(load_yaml_text("{kind: circle, r: 1}"), sink, "")
    {'r': 1.0, 'kind': 'circle'}
    >>> shape.check(load_yaml_text("{kind: circel, r: 1}"), sink, "shape")
    INVALID
    >>> print(sink.items[0].message)
    expected one of 'circle', 'box', got 'circel'
    >>> print(sink.items[0].mark, sink.items[0].key_path, sink.items[0].hint)
    <string>:1:8 shape.kind did you mean 'circle'?
    """

    tag: str
    variants: Mapping[str, Map]
    name: str = "mapping"
    doc: str = ""

    def check(
        self, node: Node, sink: Diagnostics, key_path: str
    ) -> dict[str, typing.Any] | Invalid:
        if not isinstance(node, MapNode):
            return _type_error(sink, node, self.describe(), key_path)
        tag_path = _child_path(key_path, self.tag)
        tag_node = node.get(self.tag)
        if tag_node is None:
            message = f"missing required key '{self.tag}'"
            hint = "one of: " + ", ".join(self.variants)
            sink.error(node.mark, "missing-key", message, hint=hint, key_path=tag_path)
            return INVALID
        variant = Str(enum=list(self.variants)).check(tag_node, sink, tag_path)
        if variant is INVALID:
            return INVALID
        out = self.variants[variant].check_entries(node, sink, key_path, skip=self.tag)
        out[self.tag] = variant
        return out

    def describe(self) -> str:
        return self.name

    def to_json_schema(self) -> JSONSchema:
        options = [self._variant_json(name, variant) for name, variant in self.variants.items()]
        out: JSONSchema = {"type": "object", "oneOf": options}
        if self.name != "mapping":
            out["title"] = self.name
        if self.doc:
            out["description"] = self.doc
        return out

    def _variant_json(self, name: str, variant: Map) -> JSONSchema:
        out = variant.to_json_schema()
        out["properties"] = {self.tag: {"const": name}, **out["properties"]}
        out["required"] = [self.tag, *out.get("required", [])]
        return out


@dataclass(frozen=True)
class Custom(Schema[T_co]):
    """A hook for checks a schema cannot express: ``fn(node, diagnostics, key_path)``.

    ``fn`` returns the value, or :data:`INVALID` after recording its own
    diagnostics (with codes of its choosing). ``json`` is its JSON Schema.

    >>> from mapfocus.lang.yamlsource import load_yaml_text
    >>> def even(node, sink, key_path):
    ...     value = Int().check(node, sink, key_path)
    ...     if value is INVALID or value % 2 == 0:
    ...         return value
    ...     sink.error(node.mark, "odd", f"expected an even number, got {value}",
    ...                key_path=key_path)
    ...     return INVALID
    >>> sink = Diagnostics()
    >>> Custom(even, name="even int").check(load_yaml_text("3"), sink, "n")
    INVALID
    >>> sink.items[0].code
    'odd'
    """

    fn: Callable[[Node, Diagnostics, str], T_co | Invalid]
    name: str = "custom value"
    json: Mapping[str, typing.Any] | None = None
    doc: str = ""

    def check(self, node: Node, sink: Diagnostics, key_path: str) -> T_co | Invalid:
        return self.fn(node, sink, key_path)

    def describe(self) -> str:
        return self.name

    def to_json_schema(self) -> JSONSchema:
        out: JSONSchema = dict(self.json or {})
        if self.doc:
            out.setdefault("description", self.doc)
        return out
