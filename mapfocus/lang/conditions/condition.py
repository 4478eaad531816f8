"""A compiled condition, and :func:`compile_condition`, which makes one.

Compiling is three stages -- :func:`~mapfocus.lang.conditions.checker.analyse`
(length bound, parser, checker), placing every problem it found in the file
(:func:`~mapfocus.lang.conditions.locations.mark_at`), and, when there was
none, :class:`~mapfocus.lang.conditions.compiler.Compiler` -- and its result
a frozen :class:`Condition` that any number of robots may share.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.lang.conditions.checker import Typed, analyse
from mapfocus.lang.conditions.compiler import Compiler
from mapfocus.lang.conditions.evaluation import ConditionView, Ctx, Fn, WorkCounter
from mapfocus.lang.conditions.functions import DEFAULT_FUNCTIONS, FunctionRegistry
from mapfocus.lang.conditions.locations import mark_at
from mapfocus.lang.conditions.values import truth
from mapfocus.lang.conditions.vocabulary import (
    DEFAULT_LIMITS,
    ConditionLimits,
    Expect,
    StaticType,
)
from mapfocus.model.objecttypes import TypeRegistry

__all__ = ["Condition", "compile_condition"]

_NO_NAMES: Mapping[str, str] = MappingProxyType({})


@dataclass(frozen=True)
class Condition:
    """A compiled, checked condition.

    ``result_type`` is its static type, ``types_used`` the object types it
    quantifies over, ``params_used`` and ``variables_used`` what it reads.
    ``tree`` is the typed syntax tree it was compiled from. ``reads_state``:
    whether it reads the robot's state (``me.`` fields, ``distance``,
    ``age``); ``pure``: whether it calls built-in functions only. A pure
    condition's value is a function of the view's state (if it reads it),
    objects of ``types_used``, parameters and variables: nothing else.

    >>> from mapfocus.lang.conditions.evaluation import MapView
    >>> from mapfocus.model.objecttypes import ObjectType
    >>> from mapfocus.model.robotstate import RobotState
    >>> from mapfocus.model.space import Point
    >>> from mapfocus.model.worldobject import WorldObject
    >>> types = TypeRegistry({"item": ObjectType("item")})
    >>> cond = compile_condition("any item where distance > 1.5", origin=Mark("a.yaml"),
    ...                          types=types, diagnostics=Diagnostics())
    >>> row = [WorldObject(f"i{k}", "item", Point(k, 0)) for k in range(5)]
    >>> counter = WorkCounter()
    >>> cond.test(MapView(row, RobotState("r1")), counter), counter  # i2 decides
    (True, WorkCounter(conditions=1, objects=3))
    """

    text: str
    result_type: StaticType
    types_used: frozenset[str]
    params_used: frozenset[str] = frozenset()
    variables_used: frozenset[str] = frozenset()
    tree: Typed | None = field(default=None, repr=False, compare=False)
    _fn: Fn = field(default=lambda c, o, u: None, repr=False, compare=False)
    reads_state: bool = True
    pure: bool = False

    def evaluate(self, view: ConditionView, counter: WorkCounter | None = None) -> Any:
        """The value of the expression (a bool, number, str, ... or None)."""
        if counter is not None:
            counter.conditions += 1
        return self._fn(Ctx(view, counter, self.reads_state), None, None)

    def test(self, view: ConditionView, counter: WorkCounter | None = None) -> bool:
        """The expression as a strict bool: none (or a non-bool) is False."""
        # evaluate() inlined, and truth() called only for what is neither true,
        # false nor none (numpy's bool): a guard is tested every tick, and the
        # two calls saved are a good share of a small condition's cost.
        if counter is not None:
            counter.conditions += 1
        v = self._fn(Ctx(view, counter, self.reads_state), None, None)
        return v is True or (v is not False and v is not None and truth(v))


def compile_condition(
    text: str,
    *,
    origin: Mark,
    style: str | None = None,
    types: TypeRegistry,
    functions: FunctionRegistry = DEFAULT_FUNCTIONS,
    params: Mapping[str, str] = _NO_NAMES,
    variables: Mapping[str, str] = _NO_NAMES,
    message: Mapping[str, str] | None = None,
    diagnostics: Diagnostics,
    key_path: str | None = None,
    expect: Expect = "bool",
    limits: ConditionLimits = DEFAULT_LIMITS,
    block_indent: int | None = None,
    source: str | None = None,
) -> Condition | None:
    """Check ``text`` and compile it; None after recording its diagnostics.

    ``params`` and ``variables`` map declared names to kinds (see "Static
    types"), and so does ``message``, the fields ``msg.NAME`` may read (a
    protocol's transition on a received message; None: ``msg.`` is an
    error); ``expect`` is the static type the whole expression must have
    (None: any). ``origin``, ``style``, ``block_indent`` and ``source`` place
    the diagnostics (see "Locations" in :mod:`mapfocus.lang.conditions`):
    ``origin`` is where the scalar holding ``text`` starts, ``source`` its
    exact text in the file, as the YAML loader keeps it
    (:class:`~mapfocus.lang.yamlsource.SourceSpan`).

    >>> from mapfocus.lang.conditions.evaluation import MapView
    >>> from mapfocus.model.objecttypes import AttributeSpec, ObjectType
    >>> from mapfocus.model.robotstate import RobotState
    >>> types = TypeRegistry({"robot": ObjectType("robot", {"holding": AttributeSpec("holding",
    ...                                                                            "id")})})
    >>> sink = Diagnostics()
    >>> c = compile_condition("(count robot where holding != none) + 1", origin=Mark("a.yaml"),
    ...                       types=types, diagnostics=sink, expect="number")
    >>> c.result_type, c.evaluate(MapView([], RobotState("r1")))
    ('number', 1.0)
    >>> compile_condition("count robot where distance < 1.0 == 0", origin=Mark("a.yaml", 2, 8),
    ...                   style='"', types=types, diagnostics=sink) is None
    True
    >>> print(sink.items[0].format())  # doctest: +NORMALIZE_WHITESPACE
    a.yaml:2:42: error[cond-syntax]: comparisons do not chain; a 'where' clause reaches to the
    end of the expression: put the quantifier in parentheses, e.g.
    '(count robot where distance < 1.0) == 0'
    """
    problems, typed, checker = analyse(text, types, functions, params, variables, expect,
                                       limits, message)
    for p in sorted(problems, key=lambda p: p.pos):
        mark = mark_at(origin, style, text, p.pos, block_indent, source)
        diagnostics.error(mark, p.code, p.message, hint=p.hint, key_path=key_path)
    if problems or typed is None or checker is None:
        return None
    compiler = Compiler()
    fn = compiler.compile(typed)
    return Condition(text, typed.type, frozenset(checker.types_used),
                     frozenset(checker.params_used), frozenset(checker.variables_used), typed,
                     fn, reads_state=compiler.reads_state, pure=compiler.pure)


