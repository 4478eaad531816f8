"""Action parameters that are expressions of the condition language.

An action parameter of kind ``expr`` (:class:`~mapfocus.focus.metrics.Param`
``("expr", result=KIND)``) takes an expression, not a value: it is checked
when the file is validated, against the declared types, the behaviour's
parameters and the robot's variables, and its static type against
``result``; it is evaluated when the action runs, on the robot's focused map
and state, like a condition::

    - action: set
      with: {var: target, value: "nearest item where held_by == none"}
    - action: move_to
      with: {target: var.target}

``result`` is an attribute kind (``id``, ``point``, ``float``, ``bool``, ...,
read as in "Static types" of :mod:`mapfocus.lang.conditions`), None for any
value, :data:`PLACE` for somewhere to go (an object's id, or a point), or
``=NAME``: the kind of the variable that the action's parameter ``NAME``
names (how ``set`` checks ``value`` against ``var``).

While a file is expanded, an expression becomes an :class:`ExprValue` in the
leaf's parameters (its text, where it was written, the behaviour's parameters
in scope); :func:`compile_expr` compiles one, reporting its mistakes located
in the file (``expr-type`` when its type does not fit ``result``); a robot's
compiler binds the compiled expression to the robot's view as a
:class:`BoundExpr`, which the action calls on every tick. The compiled
expression is an :class:`ExprCondition`: it keeps the kind that was wanted,
so that ``set`` stores its value in that kind (see
:func:`~mapfocus.lang.variables.stored_value`). Numbers are floats in the
language, so whether an ``int`` gets a whole number is mostly known only when
it runs; an expression that is *never* whole (``var.n + 0.5``, ``1.5``,
``inf``) is an error at once (``expr-not-whole``).

>>> from mapfocus.diagnostics import Diagnostics
>>> from mapfocus.lang.yamlsource import load_yaml
>>> from mapfocus.model.objecttypes import ObjectType, TypeRegistry
>>> types = TypeRegistry({"item": ObjectType("item")})
>>> sink = Diagnostics()
>>> node = load_yaml("b.yaml", text="value: count item", diagnostics=sink).get("value")
>>> compile_expr(ExprValue("count item", node, result="id"), types, {"n": "int"},
...              diagnostics=sink) is None
True
>>> print(sink.items[0].format())  # doctest: +NORMALIZE_WHITESPACE
b.yaml:1:8: error[expr-type]: this expression is a number, but an id is wanted here
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Final

from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.lang.conditions import (
    DEFAULT_FUNCTIONS,
    Condition,
    ConditionView,
    FunctionRegistry,
    WorkCounter,
    compile_condition,
)
from mapfocus.lang.conditions.checker import Ref, Typed
from mapfocus.lang.conditions.locations import mark_at
from mapfocus.lang.conditions.syntax import Binary, Const, Quantifier, Unary
from mapfocus.lang.conditions.vocabulary import StaticType, kind_type, lenient
from mapfocus.lang.yamlsource import ScalarNode

__all__ = ["PLACE", "BoundExpr", "ExprCondition", "ExprValue", "accepted_types",
           "compile_expr", "expr_text", "never_whole"]

#: ``result`` of a parameter that says where to go: an object's id or a point.
PLACE: Final = "place"

_NO_NAMES: Mapping[str, Any] = MappingProxyType({})
_ARTICLE: Mapping[str, str] = {"id": "an id", "str": "a string", "number": "a number",
                               "bool": "a bool", "point": "a point", "none": "none",
                               "any": "any value"}


@dataclass(frozen=True)
class ExprValue:
    """An expression written as an action's argument, before it is compiled.

    ``node`` is the YAML scalar it was written in (for locations), ``result``
    the kind its value must have (see the module), ``params`` the kinds of
    the behaviour's parameters it may read as ``$name`` and ``bindings``
    their values where the behaviour was called.
    """

    text: str
    node: ScalarNode | None = field(default=None, compare=False, repr=False)
    result: str | None = None
    params: Mapping[str, str] = field(default_factory=dict)
    bindings: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def __str__(self) -> str:
        return self.text


def expr_text(node: ScalarNode) -> str:
    """The expression a scalar holds: a string as written, a YAML number or
    boolean as the condition language writes it (``0``, ``true``, ``none``)."""
    v = node.value
    if v is None:
        return "none"
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def accepted_types(result: str | None) -> frozenset[StaticType] | None:
    """The static types an expression may have for ``result`` (None: any)."""
    if result is None or result == "any":
        return None
    if result == PLACE:
        return frozenset({"id", "str", "point"})
    t = kind_type(result)
    if t in ("id", "str"):  # ids and strings are one family in the language
        return frozenset({"id", "str"})
    return None if t == "any" else frozenset({t})


@dataclass(frozen=True)
class ExprCondition(Condition):
    """A compiled action argument: a :class:`~mapfocus.lang.conditions.Condition`
    that also keeps ``wanted``, the ``result`` it was checked against (the
    variable's kind for ``set``'s ``value``), for the action that stores it."""

    wanted: str | None = None


def never_whole(typed: Typed | None) -> int | None:
    """Where (a character offset) an expression shows that its value is never a
    whole number, or None when it may be one (or when it is none).

    Only what the text proves: a literal that is not whole (``0.5``, ``inf``),
    its negation, and a whole number plus or minus one (whole: an integral
    literal, ``count``, a declared ``int`` variable, parameter or attribute,
    and their sums, differences and products). ``var.n / 2`` and ``me.x`` may
    be whole: the action's runtime rule decides those.
    """
    return _never_whole(typed) if typed is not None else None


def _whole(t: Typed) -> bool:
    node = t.node
    if isinstance(node, Const):
        v = node.value
        return isinstance(v, float) and math.isfinite(v) and v.is_integer()
    if isinstance(node, Quantifier):
        return node.kind == "count"
    if isinstance(node, Unary) and node.op == "-":
        return _whole(t.children[0])
    if isinstance(node, Binary) and node.op in ("+", "-", "*"):
        return all(_whole(k) for k in t.children)
    return isinstance(t.ref, Ref) and t.ref.kind == "int"  # a declared int: var, $, attribute


def _never_whole(t: Typed) -> int | None:
    node = t.node
    if isinstance(node, Const):
        v = node.value
        whole = isinstance(v, float) and math.isfinite(v) and v.is_integer()
        return None if whole or not isinstance(v, float) else node.pos
    if isinstance(node, Unary) and node.op == "-":
        return _never_whole(t.children[0])
    if isinstance(node, Binary) and node.op in ("+", "-"):
        a, b = t.children
        if _whole(a):
            return _never_whole(b)
        if _whole(b):
            return _never_whole(a)
    return None


def compile_expr(value: ExprValue, types: Any, variables: Mapping[str, str] = _NO_NAMES, *,
                 functions: FunctionRegistry = DEFAULT_FUNCTIONS, diagnostics: Diagnostics,
                 key_path: str | None = None, type_code: str = "expr-type") -> Condition | None:
    """Compile ``value`` (None after recording its diagnostics, located where
    it was written); its static type must fit ``value.result`` (else an
    error with code ``type_code``: ``message-field-type`` for a field of a
    message)."""
    node = value.node
    span = None if node is None else node.span
    origin = (Mark("<expression>") if node is None else
              node.mark if span is None else span.mark)
    compiled = compile_condition(
        value.text, origin=origin, style=None if node is None else node.style, types=types,
        functions=functions, params=dict(value.params), variables=dict(variables),
        diagnostics=diagnostics, key_path=key_path, expect=None,
        block_indent=None if span is None else span.indent,
        source=None if span is None else span.text)
    if compiled is None:
        return None
    wanted = accepted_types(value.result)
    got = compiled.result_type
    # A bare `none` fits every kind: it clears a variable.
    if wanted is not None and got not in wanted and not lenient(got) and got != "none":
        assert value.result is not None  # wanted is None otherwise
        names = ("an object's id or a point" if value.result == PLACE
                 else _ARTICLE[kind_type(value.result)])
        diagnostics.error(origin, type_code, f"this expression is {_ARTICLE[got]}, but "
                          f"{names} is wanted here", key_path=key_path)
        return None
    at = never_whole(compiled.tree) if value.result == "int" else None
    if at is not None:
        # An int holds whole numbers only; `set` would fail every time it ran.
        diagnostics.error(
            mark_at(origin, None if node is None else node.style, value.text, at,
                    None if span is None else span.indent, None if span is None else span.text),
            "expr-not-whole", "this expression is never a whole number, but an int is "
            "wanted here", hint="make the variable (or field) a float, or round the value "
            "with floor(...) or ceil(...)", key_path=key_path)
        return None
    return ExprCondition(**{f.name: getattr(compiled, f.name)
                            for f in dataclasses.fields(compiled) if f.init},
                         wanted=value.result)


class BoundExpr:
    """A compiled expression bound to one robot's view: :meth:`value` is its
    value now (never raises; None when it has none). With a ``counter``
    (bounded computation), every evaluation charges it one condition and the
    objects its quantifiers and selections examine."""

    __slots__ = ("condition", "counter", "view")

    def __init__(self, condition: Condition, view: ConditionView,
                 counter: WorkCounter | None = None) -> None:
        self.condition, self.view, self.counter = condition, view, counter

    def value(self) -> Any:
        return self.condition.evaluate(self.view, self.counter)

    @property
    def kind(self) -> str | None:
        """The kind the value was checked against (``int`` for an int
        variable's ``set``), None when any value was allowed."""
        return self.condition.wanted if isinstance(self.condition, ExprCondition) else None

    def __repr__(self) -> str:
        return f"BoundExpr({self.condition.text!r})"
