"""Rule-file parameters: the ``params:`` section, named values of a rule set.

A rule file may name the numbers its conditions are written with, so that a
scenario (or a sweep) can set them without editing the file::

    params:
      help_call_age: {kind: float, default: 3, min: 0, doc: "s: how old a help call may be"}

    conditions:
      help_called: "any communication where kind == 'help_call' and age < $help_call_age"

``$NAME`` reads the parameter in the rule file's ``conditions:`` and in its
Selector (``when:``, and a ``choose:`` game's ``options.where``,
``players`` and utilities), the ``$`` of behaviour parameters
(docs/authoring.md). Unlike a behaviour's parameters, a rule parameter has one
value for the whole run: its ``default``, or the value the scenario gives it
(``params: {help_call_age: 5}``, or ``--set params.help_call_age=5``). Its
value is therefore bound when the rule set is loaded: a condition is checked
with the parameter's kind (its mistakes located in the file as written), then
compiled with the value written in its place (:func:`bind_text`), so that
what runs is the condition with that literal -- ``age < $help_call_age`` with
the default 3 runs as ``age < 3``, exactly the condition the file held before.

A parameter's kind is ``float``, ``int``, ``bool`` or ``str``; ``min`` and
``max`` bound a number. A value of another kind, or out of bounds, is refused
(:func:`check_param_value`): in a scenario file located at the value
(``param-type``), on the command line in one line.

>>> from mapfocus.lang.yamlsource import load_yaml
>>> sink = Diagnostics()
>>> root = load_yaml("r.yaml", text="{age: {kind: float, default: 3, min: 0}, "
...                  "n: {kind: int, default: 0.5}}", diagnostics=sink)
>>> found: dict[str, RuleParam] = {}
>>> parse_params(root, sink, found)
>>> found["age"].default, [d.format() for d in sink.items]
(3.0, ['r.yaml:1:66: error[param-default]: n: expected an integer, got 0.5 (at params.n.default)'])
>>> bind_text("any communication where age < $age", {"age": 2.5})
'any communication where age < 2.5'
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Final

from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.lang.conditions.lexer import tokenize
from mapfocus.lang.schema import INVALID, Field, Float, Map, MapOf, Str, validate
from mapfocus.lang.schema import Any as AnyValue
from mapfocus.lang.yamlsource import MapNode, Node

__all__ = [
    "PARAMS",
    "PARAM_KINDS",
    "PYTHON_TYPES",
    "RuleParam",
    "bind_text",
    "check_param_value",
    "literal",
    "merge_params",
    "parse_params",
]

#: The kinds a rule parameter may have.
PARAM_KINDS: Final[tuple[str, ...]] = ("float", "int", "bool", "str")
#: The Python type a sweep's ``--set params.NAME=V`` is typed by, per kind.
PYTHON_TYPES: Final[Mapping[str, type]] = {"float": float, "int": int, "bool": bool,
                                           "str": str}

#: One declaration: ``{kind: K, default: V, min: A, max: B, doc: ...}``.
PARAM = Map({
    "kind": Field(Str(enum=PARAM_KINDS), required=True, doc="the parameter's kind"),
    "default": Field(AnyValue, required=True, doc="its value unless the scenario sets one"),
    "min": Field(Float(), doc="the smallest value allowed (numbers)"),
    "max": Field(Float(), doc="the largest value allowed (numbers)"),
    "doc": Field(Str(), doc="what it means"),
}, name="rule parameter")
#: The section: parameter name -> declaration.
PARAMS = MapOf(PARAM, key=Str(pattern=r"[A-Za-z_][A-Za-z0-9_]*"))


@dataclass(frozen=True)
class RuleParam:
    """A declared rule parameter: ``kind`` (one of :data:`PARAM_KINDS`), its
    ``default`` (of that kind), optional bounds, where it was declared."""

    name: str
    kind: str
    default: Any
    min: float | None = None
    max: float | None = None
    mark: Mark | None = None
    doc: str = ""


def check_param_value(decl: RuleParam, value: Any, where: str) -> Any:
    """``value`` as parameter ``decl`` holds it (a float for a float given as
    ``5``); :class:`ValueError` naming ``where`` when it is not of the kind
    or out of the bounds.

    >>> p = RuleParam("age", "float", 3.0, min=0.0)
    >>> check_param_value(p, 5, "params.age")
    5.0
    >>> check_param_value(p, -1, "params.age")
    Traceback (most recent call last):
    ...
    ValueError: params.age: expected a number >= 0, got -1
    >>> check_param_value(p, "soon", "params.age")
    Traceback (most recent call last):
    ...
    ValueError: params.age: expected a number, got 'soon'
    """
    kind = decl.kind
    if kind == "bool":
        if not isinstance(value, bool):
            raise ValueError(f"{where}: expected true or false, got {value!r}")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise ValueError(f"{where}: expected a string, got {value!r}")
        return value
    number = isinstance(value, int | float) and not isinstance(value, bool)
    if kind == "int" and not (number and float(value).is_integer()):
        raise ValueError(f"{where}: expected an integer, got {value!r}")
    if not number or not math.isfinite(value):
        raise ValueError(f"{where}: expected a {'number' if kind == 'float' else kind}, "
                         f"got {value!r}")
    low = "" if decl.min is None else f">= {decl.min:g}"
    high = "" if decl.max is None else f"<= {decl.max:g}"
    if (decl.min is not None and value < decl.min) or (decl.max is not None and
                                                       value > decl.max):
        bounds = " and ".join(b for b in (low, high) if b)
        raise ValueError(f"{where}: expected a number {bounds}, got {value!r}")
    return int(value) if kind == "int" else float(value)


def literal(value: Any) -> str:
    """``value`` as the condition language writes it.

    >>> literal(3.0), literal(2.5), literal(-1.0), literal(True), literal("it's")
    ('3', '2.5', '(-1)', 'true', "'it\\\\'s'")
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace("'", "\\'").replace("\n", "\\n")
        return "'" + escaped.replace("\t", "\\t") + "'"
    number = float(value)
    text = str(int(number)) if number.is_integer() and abs(number) < 1e15 else repr(number)
    return f"({text})" if number < 0 else text


def bind_text(text: str, values: Mapping[str, Any]) -> str:
    """``text`` with every ``$NAME`` of ``values`` replaced by its :func:`literal`
    (found by the language's own lexer, so a ``$`` inside a string is left alone)."""
    out, last = [], 0
    for token in tokenize(text):
        if token.kind == "param" and token.value in values:
            out.append(text[last:token.pos])
            out.append(literal(values[str(token.value)]))
            last = token.pos + len(token.text)
    out.append(text[last:])
    return "".join(out)


def parse_params(node: Node | None, sink: Diagnostics, found: dict[str, RuleParam]) -> None:
    """Add the declarations of a ``params:`` section to ``found``, reporting
    their mistakes (``param-default``: a default not of the kind, or out of
    bounds; ``param-conflict``: two different declarations of one name)."""
    if node is None:
        return
    value = validate(node, PARAMS, sink, "params")
    if value is INVALID or not isinstance(node, MapNode):
        return
    for name, decl in value.items():
        entry = node.get(name)
        if decl is INVALID or not isinstance(entry, MapNode):
            continue
        if decl.get("kind") in (INVALID, None):
            continue
        kind = str(decl["kind"])
        raw = RuleParam(name, kind, None, decl.get("min"), decl.get("max"),
                        entry.mark, decl.get("doc", ""))
        default_node = entry.get("default")
        try:
            default = check_param_value(raw, decl.get("default"), name)
        except ValueError as exc:
            sink.error(default_node.mark if default_node is not None else entry.mark,
                       "param-default", str(exc), key_path=f"params.{name}.default")
            continue
        _add(found, RuleParam(name, kind, default, raw.min, raw.max, raw.mark, raw.doc), sink)


def merge_params(into: dict[str, RuleParam], other: Mapping[str, RuleParam],
                 sink: Diagnostics) -> None:
    """Add an imported file's parameters to ``into`` (see :func:`parse_params`)."""
    for decl in other.values():
        _add(into, decl, sink)


def _add(found: dict[str, RuleParam], decl: RuleParam, sink: Diagnostics) -> None:
    known = found.get(decl.name)
    if known is not None and (known.kind, known.default, known.min, known.max) != (
            decl.kind, decl.default, decl.min, decl.max):
        sink.error(decl.mark or Mark("<rules>"), "param-conflict",
                   f"parameter '{decl.name}' is also declared, differently, at {known.mark}",
                   key_path=f"params.{decl.name}")
        return
    found.setdefault(decl.name, decl)
