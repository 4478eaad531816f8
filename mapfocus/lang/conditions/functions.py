"""The functions a condition may call, and their registry.

A condition calls only functions of a :class:`FunctionRegistry`; each one
declares the kinds of its parameters and of its result, so that the checker
can type a call like any other expression and the compiler can normalise
what an outside function returns (see "Semantics" in
:mod:`mapfocus.lang.conditions`). The built-ins are :data:`BUILTIN_FUNCTIONS`;
:data:`DEFAULT_FUNCTIONS` adds the installed plugins' (the ``mapfocus.conditions``
entry-point group)::

    >>> BUILTIN_FUNCTIONS.names()[:4]
    ['abs', 'angle_diff', 'atan2', 'ceil']
    >>> dist = BUILTIN_FUNCTIONS.get("dist")
    >>> dist.params, dist.returns, dist.fn(0.0, 0.0, 3.0, 4.0)
    (('number', 'number', 'number', 'number'), 'number', 5.0)
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from mapfocus.errors import RegistryError
from mapfocus.lang.conditions.vocabulary import FUNCTION_KINDS, KEYWORDS, FunctionKind
from mapfocus.model.space import angle_diff
from mapfocus.registry import Registry

__all__ = ["BUILTIN_FUNCTIONS", "DEFAULT_FUNCTIONS", "Function", "FunctionRegistry"]

_F = TypeVar("_F", bound=Callable[..., Any])


@dataclass(frozen=True)
class Function:
    """A function the language may call: typed parameters and result.

    With ``variadic`` the last parameter kind repeats (at least
    ``len(params)`` arguments).
    """

    name: str
    params: tuple[FunctionKind, ...]
    returns: FunctionKind
    fn: Callable[..., Any]
    variadic: bool = False
    doc: str = ""

    def arity_text(self) -> str:
        n = len(self.params)
        count = f"at least {n}" if self.variadic else str(n)
        return f"{count} argument{'' if n == 1 and not self.variadic else 's'}"


_NAME_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


class FunctionRegistry(Registry[Function]):
    """Named functions of the language, each with typed parameters.

    A :class:`~mapfocus.registry.Registry` of :class:`Function`, filled from
    the ``mapfocus.conditions`` entry-point group; :meth:`register` is the
    decorator that declares the kinds:

    >>> reg = BUILTIN_FUNCTIONS.copy()
    >>> @reg.register("sq", params=("number",), returns="number")
    ... def sq(x):
    ...     "The square of x."
    ...     return x * x
    >>> reg.get("sq").params, "sq" in BUILTIN_FUNCTIONS
    (('number',), False)
    """

    kind = "function"
    plugin_kind = "conditions"

    def __init__(self, functions: Iterable[Function] = ()) -> None:
        super().__init__()
        for f in functions:
            self.add(f.name, f)

    def add(self, name: str, entry: Function) -> Function:
        """Add ``entry`` as ``name`` (its own name): a free, non-reserved identifier."""
        if not _NAME_RE.match(name) or name in KEYWORDS:
            raise RegistryError(f"function name {name!r} is not a usable identifier")
        if entry.name != name:
            raise RegistryError(f"function '{entry.name}' registered as '{name}'")
        bad = [k for k in (*entry.params, entry.returns) if k not in FUNCTION_KINDS]
        if bad:
            raise RegistryError(f"function '{name}': kinds must be among {FUNCTION_KINDS}")
        if entry.variadic and not entry.params:
            raise RegistryError(f"variadic function '{name}' needs at least one parameter")
        return super().add(name, entry)

    def register(self, name: str, *, params: Sequence[FunctionKind], returns: FunctionKind,
                 variadic: bool = False) -> Callable[[_F], _F]:
        """Decorator registering ``fn`` as ``name``; its docstring documents it."""

        def deco(fn: _F) -> _F:
            doc = (fn.__doc__ or "").strip()
            self.add(name, Function(name, tuple(params), returns, fn, variadic, doc))
            return fn

        return deco


def _has_nan(values: Sequence[float]) -> bool:
    return any(v != v for v in values)


def _builtins() -> FunctionRegistry:
    reg = FunctionRegistry()

    # Every builtin is total on floats (nan/inf included), so none of them
    # ever reaches the call's exception fallback.
    @reg.register("abs", params=("number",), returns="number")
    def abs_(x: float) -> float:
        """The absolute value of x."""
        return abs(x)

    @reg.register("min", params=("number", "number"), returns="number", variadic=True)
    def min_(*xs: float) -> float:
        """The smallest argument; nan if any is nan (whatever the order)."""
        return math.nan if _has_nan(xs) else min(xs)

    @reg.register("max", params=("number", "number"), returns="number", variadic=True)
    def max_(*xs: float) -> float:
        """The largest argument; nan if any is nan (whatever the order)."""
        return math.nan if _has_nan(xs) else max(xs)

    @reg.register("sqrt", params=("number",), returns="number")
    def sqrt(x: float) -> float:
        """The square root of x; nan when x < 0."""
        return math.sqrt(x) if x >= 0 else math.nan

    @reg.register("dist", params=("number",) * 4, returns="number")
    def dist(x1: float, y1: float, x2: float, y2: float) -> float:
        """The distance between (x1, y1) and (x2, y2)."""
        return math.hypot(x1 - x2, y1 - y2)

    @reg.register("hypot", params=("number", "number"), returns="number")
    def hypot(x: float, y: float) -> float:
        """sqrt(x*x + y*y) without overflow."""
        return math.hypot(x, y)

    @reg.register("floor", params=("number",), returns="number")
    def floor(x: float) -> float:
        """The largest integer <= x (inf and nan unchanged)."""
        return float(math.floor(x)) if math.isfinite(x) else x

    @reg.register("ceil", params=("number",), returns="number")
    def ceil(x: float) -> float:
        """The smallest integer >= x (inf and nan unchanged)."""
        return float(math.ceil(x)) if math.isfinite(x) else x

    @reg.register("clamp", params=("number",) * 3, returns="number")
    def clamp(x: float, lo: float, hi: float) -> float:
        """x limited to [lo, hi]; nan if any argument is nan."""
        return math.nan if _has_nan((x, lo, hi)) else min(max(x, lo), hi)

    @reg.register("atan2", params=("number", "number"), returns="number")
    def atan2(y: float, x: float) -> float:
        """The angle of (x, y) in radians, in [-pi, pi]."""
        return math.atan2(y, x)

    @reg.register("angle_diff", params=("number", "number"), returns="number")
    def angle_diff_(a: float, b: float) -> float:
        """The smallest absolute difference of two angles (radians), in [0, pi]."""
        return angle_diff(a, b) if math.isfinite(a - b) else math.nan

    @reg.register("point", params=("number", "number"), returns="point")
    def point(x: float, y: float) -> tuple[float, float, float]:
        """The point (x, y) of the floor, e.g. a message field point(me.x, me.y)."""
        return (x, y, 0.0)

    @reg.register("pdist", params=("point", "point"), returns="number")
    def pdist(p: tuple[float, ...], q: tuple[float, ...]) -> float:
        """The distance between points p and q on the floor (z ignored), e.g. a
        bid 100 - pdist(point(me.x, me.y), msg.position)."""
        dx, dy = p[0] - q[0], p[1] - q[1]
        return math.sqrt(dx * dx + dy * dy)

    @reg.register("startswith", params=("str", "str"), returns="bool")
    def startswith(s: str, prefix: str) -> bool:
        """True when s starts with prefix, e.g. startswith(source, "robot:")."""
        return s.startswith(prefix)

    @reg.register("has", params=("str", "str"), returns="bool")
    def has(words: str, word: str) -> bool:
        """True when word is one of the space-separated words, e.g. a teammate's
        has(capabilities, "gripper")."""
        return word in words.split()

    return reg


#: The built-in functions only; copy it to add your own (see :class:`FunctionRegistry`).
#: The compiler trusts exactly these to be pure (a plugin's function may not be).
BUILTIN_FUNCTIONS = _builtins()
#: The functions of the default bundle (:meth:`mapfocus.lang.plugins.Plugins.default`):
#: the built-ins and, loaded on first use, the installed plugins'.
DEFAULT_FUNCTIONS = BUILTIN_FUNCTIONS.copy().defer_plugins()

