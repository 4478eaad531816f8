"""Per-robot variables: the ``variables:`` section of rule and behaviour files.

A robot's memory, declared once with a kind and a default, never shared::

    variables:
      target: {kind: id, default: none, doc: the item I am going for}
      reported: {kind: int, default: 0}

Every robot gets its own copy of every variable, starting at its default
(none when the declaration gives none; a plain ``none`` or ``null`` says so). Conditions read one as
``var.NAME`` (typed by its kind, see "Static types" in
:mod:`mapfocus.lang.conditions`), the ``set`` action writes one
(``{action: set, with: {var: target, value: "nearest item where held_by ==
none"}}``, its value checked against the kind), and actions that take an
expression (``move_to`` with ``target: var.target``) read one.

A variable may be declared in several files (say a rule file and the
behaviour file importing it) if the declarations agree; two different
declarations of one name are an error (``variable-conflict``).

A variable always holds a value of its kind, or none (:func:`stored_value`,
the rule ``set`` applies): the condition language computes with floats, so
``set`` stores a whole number in an ``int`` variable as an int (``var.n + 1``
is ``1``, not ``1.0``) and a point as a :class:`~mapfocus.model.space.Point`,
like the defaults; a value a variable cannot hold (``var.n / 2`` when ``n`` is
odd) is never rounded nor stored: ``set`` fails and the variable keeps its
value. A value that is never whole (``var.n + 0.5``) is a static error
(``expr-not-whole``) where the file is checked.

>>> from mapfocus.lang.yamlsource import load_yaml
>>> sink = Diagnostics()
>>> root = load_yaml("b.yaml", text="variables: {target: {kind: id, default: none}, "
...                  "n: {kind: int, default: 0}}", diagnostics=sink)
>>> found: dict[str, VariableDecl] = {}
>>> parse_variables(root.get("variables"), sink, found)
>>> [(v.name, v.kind, v.default) for v in found.values()], sink.items
([('target', 'id', None), ('n', 'int', 0)], [])
>>> parse_variables(load_yaml("b.yaml", text="{x: {kind: idd}, y: {kind: int, default: a}}",
...                           diagnostics=sink), sink, {})
>>> for d in sink.items:
...     print(d.format())  # doctest: +NORMALIZE_WHITESPACE
b.yaml:1:12: error[variable-kind]: unknown variable kind 'idd' (at variables.x.kind);
    did you mean 'id'?
b.yaml:1:42: error[variable-default]: the default of 'y' must be an int, got str 'a'
    (at variables.y.default)
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Final

import numpy as np

from mapfocus.diagnostics import Diagnostics, Mark, did_you_mean
from mapfocus.lang.schema import Any as AnyValue
from mapfocus.lang.schema import Field, Map, MapOf, OneOf, Str, check_keys, describe_node
from mapfocus.lang.yamlsource import MapNode, Node, ScalarNode, SeqNode
from mapfocus.model.space import Point

__all__ = [
    "VARIABLE",
    "VARIABLES",
    "VARIABLE_KINDS",
    "VariableDecl",
    "merge_variables",
    "parse_variables",
    "stored_value",
    "variable_kinds",
]

#: The kinds a variable may have (as attribute kinds read in conditions).
VARIABLE_KINDS: Final[tuple[str, ...]] = ("id", "str", "int", "float", "bool", "point")

#: One declaration: ``{kind: K, default: V, doc: ...}``.
VARIABLE = Map({
    "kind": Field(Str(enum=VARIABLE_KINDS), required=True, doc="the variable's kind"),
    "default": Field(AnyValue, doc="its value when the robot starts (default: none); "
                                   "a point is [x, y] or [x, y, z]"),
    "doc": Field(Str(), doc="what it holds"),
}, name="variable")
#: The section: variable name -> declaration, or just its kind (``seen: bool``).
VARIABLES = MapOf(OneOf(VARIABLE, Str(enum=VARIABLE_KINDS)))

_ARTICLE = {"id": "an id", "str": "a string", "int": "an int", "float": "a number",
            "bool": "a bool", "point": "a point [x, y] or [x, y, z]"}


@dataclass(frozen=True)
class VariableDecl:
    """A declared variable: its ``kind`` (one of :data:`VARIABLE_KINDS`), its
    ``default`` (None for none; a :class:`~mapfocus.model.space.Point` for a
    point) and where it was declared."""

    name: str
    kind: str
    default: Any = None
    mark: Mark | None = None
    doc: str = ""


def stored_value(kind: str, value: Any) -> Any:
    """``value`` as a variable of ``kind`` holds it; :class:`ValueError` when it
    cannot hold it (the caller, ``set``, then leaves the variable as it was).

    none clears a variable of any kind. An ``int`` takes a whole, finite
    number (``4.0`` becomes ``4``; ``2.5``, ``inf`` and ``nan`` are refused,
    never rounded: round with ``floor``/``ceil`` in the expression), a
    ``float`` any number, a ``bool`` a boolean (``true`` is not ``1``), an
    ``id`` or ``str`` a string, a ``point`` two or three finite coordinates
    (a :class:`~mapfocus.model.space.Point`, as its default is). Another kind
    (a plugin's) is stored as it is.

    >>> stored_value("int", 3.0), stored_value("float", 2), stored_value("point", (1.0, 2.0, 0.0))
    (3, 2.0, Point(1, 2, 0))
    >>> stored_value("int", 2.5)
    Traceback (most recent call last):
    ...
    ValueError: an int variable holds whole numbers, not 2.5
    """
    if value is None or kind not in VARIABLE_KINDS:
        return value
    number = _real(value)
    if kind == "int" and number:
        if isinstance(value, numbers.Integral):
            return int(value)
        x = float(value)
        if math.isfinite(x) and x.is_integer():
            return int(x)
    elif kind == "float" and number:
        return float(value)
    elif kind == "bool" and isinstance(value, bool | np.bool_):
        return bool(value)
    elif kind in ("id", "str") and isinstance(value, str):
        return str(value)
    elif kind == "point" and isinstance(value, tuple | list) and len(value) in (2, 3):
        coords = [float(c) for c in value if _real(c)]
        if len(coords) == len(value) and all(math.isfinite(c) for c in coords):
            return Point(*coords)
    what = {"int": "whole numbers", "float": "numbers", "bool": "true or false",
            "id": "ids", "str": "strings", "point": "points of finite coordinates"}[kind]
    article = "an" if kind[0] in "aeiou" else "a"
    raise ValueError(f"{article} {kind} variable holds {what}, not {value!r}")


def _real(value: object) -> bool:
    """A real number, not a boolean (``true`` is not ``1`` in the language)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def variable_kinds(decls: Mapping[str, VariableDecl]) -> dict[str, str]:
    """Name -> kind, as the condition checker takes them."""
    return {name: d.kind for name, d in decls.items()}


def parse_variables(node: Node | None, sink: Diagnostics, into: dict[str, VariableDecl],
                    where: str = "variables") -> None:
    """Read a ``variables:`` section into ``into``, recording every mistake."""
    if node is None:
        return
    if not isinstance(node, MapNode):
        sink.error(node.mark, "type", f"'variables' maps names to {{kind, default}}, got "
                   f"{describe_node(node)}", key_path=where)
        return
    for name, body in node.items():
        path = f"{where}.{name}"
        kn = node.key_node(name)
        at = kn.mark if kn is not None else node.mark
        if not name.isidentifier():
            sink.error(at, "variable-name", f"variable name '{name}' is not an identifier",
                       hint="letters, digits and '_', not starting with a digit",
                       key_path=path)
            continue
        decl = _declaration(name, body, at, sink, path)
        if decl is not None:
            merge_variables(into, {name: decl}, sink)


def _declaration(name: str, body: Node, at: Mark, sink: Diagnostics, path: str
                 ) -> VariableDecl | None:
    if isinstance(body, ScalarNode) and isinstance(body.value, str):
        body_kind: Node | None = body  # the shorthand `target: id`
        body_map: MapNode | None = None
    elif isinstance(body, MapNode):
        check_keys(body, VARIABLE, sink, path)
        body_kind, body_map = body.get("kind"), body
    else:
        sink.error(body.mark, "type", f"variable '{name}' is {{kind: ..., default: ...}} or a "
                   f"kind, got {describe_node(body)}", key_path=path)
        return None
    if body_kind is None:
        sink.error(body.mark, "missing-key", f"variable '{name}' needs a 'kind'",
                   hint="one of: " + ", ".join(VARIABLE_KINDS), key_path=f"{path}.kind")
        return None
    kind = body_kind.value if isinstance(body_kind, ScalarNode) else None
    kind_path = path if body_map is None else f"{path}.kind"
    if kind not in VARIABLE_KINDS:
        sink.error(body_kind.mark, "variable-kind", f"unknown variable kind {_show(kind)}",
                   hint=did_you_mean(str(kind), VARIABLE_KINDS)
                   or "one of: " + ", ".join(VARIABLE_KINDS), key_path=kind_path)
        return None
    assert isinstance(kind, str)
    default: Any = None
    doc = ""
    if body_map is not None:
        dnode = body_map.get("default")
        if dnode is not None:
            default = _default(name, kind, dnode, sink, f"{path}.default")
            if default is _BAD:
                return None
        doc_node = body_map.get("doc")
        if isinstance(doc_node, ScalarNode) and isinstance(doc_node.value, str):
            doc = doc_node.value
    return VariableDecl(name, kind, default, at, doc)


def _show(value: Any) -> str:
    return f"'{value}'" if isinstance(value, str) else repr(value)


_BAD: Any = object()


def _default(name: str, kind: str, node: Node, sink: Diagnostics, path: str) -> Any:
    """The default as the robot holds it, or :data:`_BAD` after reporting it."""
    value = node.value if isinstance(node, ScalarNode) else _BAD
    # none is every variable's "unset": YAML's null, or a plain `none` as the
    # condition language writes it (a quoted "none" stays a string).
    if isinstance(node, ScalarNode) and (value is None or (value == "none"
                                                            and node.style is None)):
        return None
    ok: Any = _BAD
    if kind == "point" and isinstance(node, SeqNode) and len(node.items) in (2, 3):
        coords = [float(i.value) for i in node.items if isinstance(i, ScalarNode)
                  and isinstance(i.value, int | float) and not isinstance(i.value, bool)]
        if len(coords) == len(node.items):
            ok = Point(*coords)
    elif kind in ("id", "str"):
        ok = value if isinstance(value, str) else _BAD
    elif kind == "int":
        ok = value if isinstance(value, int) and not isinstance(value, bool) else _BAD
    elif kind == "float":
        ok = (float(value) if isinstance(value, int | float) and not isinstance(value, bool)
              else _BAD)
    elif kind == "bool":
        ok = value if isinstance(value, bool) else _BAD
    if ok is _BAD:
        sink.error(node.mark, "variable-default",
                   f"the default of '{name}' must be {_ARTICLE[kind]}, got {describe_node(node)}",
                   key_path=path)
    return ok


def merge_variables(into: dict[str, VariableDecl], other: Mapping[str, VariableDecl],
                    sink: Diagnostics) -> None:
    """Add ``other``'s declarations to ``into``; a name declared twice differently
    is a ``variable-conflict`` (at the later declaration)."""
    for name, decl in other.items():
        known = into.get(name)
        if known is None:
            into[name] = decl
        elif (known.kind, known.default) != (decl.kind, decl.default):
            sink.error(decl.mark or Mark("<variables>"), "variable-conflict",
                       f"variable '{name}' is declared as {_describe(decl)} here and as "
                       f"{_describe(known)} at {known.mark}",
                       hint="declare it once, in a file both import", key_path=f"variables.{name}")


def _describe(decl: VariableDecl) -> str:
    default = "none" if decl.default is None else repr(decl.default)
    return f"{decl.kind} (default {default})"
