"""The condition language of the Selector and of behaviour trees (sections 3.3, 4.3).

The Selector "takes as input the focused map ... and sets a set of boolean
conditions which will trigger the appropriate behavior". Those conditions are
written in YAML as small expressions over the robot's focused map and its own
state, for example::

    any item where distance < 0.3
    me.holding != none and not any robot where dist(x, y, $home_x, $home_y) < 1.5
    any communication where kind == "help" and addressee == "*"

An expression is compiled once, when the rule file is checked, and evaluated
on every tick. Compiling runs a tokenizer, a Pratt parser with an explicit
depth limit, and a static checker, and reports every problem it finds as a
located :class:`~mapfocus.diagnostics.Diagnostic`; nothing is ever handed to
Python's ``eval``. A valid expression becomes a tree of Python closures that
never raises, whatever the data in the focused map::

    >>> from mapfocus.diagnostics import Diagnostics, Mark
    >>> from mapfocus.model.space import Point
    >>> from mapfocus.model.objecttypes import ObjectType, TypeRegistry
    >>> from mapfocus.model.robotstate import RobotState
    >>> from mapfocus.model.worldobject import WorldObject
    >>> types = TypeRegistry({"item": ObjectType("item"), "robot": ObjectType("robot")})
    >>> sink = Diagnostics()
    >>> near = compile_condition("any item where distance < 0.3", origin=Mark("b.yaml", 4, 12),
    ...                          types=types, diagnostics=sink)
    >>> view = MapView([WorldObject("i1", "item", Point(0.2, 0.1))], RobotState("r1"))
    >>> near.test(view), near.types_used
    (True, frozenset({'item'}))
    >>> compile_condition("any itme where distanse < 0.3", origin=Mark("b.yaml", 4, 12),
    ...                   types=types, diagnostics=sink) is None
    True
    >>> for d in sink.items:
    ...     print(d.format())
    b.yaml:4:16: error[cond-unknown-type]: unknown object type 'itme'; did you mean 'item'?

Grammar
    In EBNF, from the loosest binding to the tightest::

        condition   = expr ;
        expr        = disjunction ;
        disjunction = conjunction { "or" conjunction } ;
        conjunction = negation { "and" negation } ;
        negation    = "not" negation | comparison ;
        comparison  = sum [ compare_op sum | [ "not" ] "in" list ] ;   (* no chains *)
        compare_op  = "<" | "<=" | ">" | ">=" | "==" | "!=" ;
        sum         = product { ( "+" | "-" ) product } ;
        product     = unary { ( "*" | "/" ) unary } ;
        unary       = "-" unary | primary ;
        primary     = literal | "(" expr ")" | quantifier | call | reference ;
        quantifier  = ( "any" | "all" | "count" | "min_distance" ) NAME [ "where" expr ] ;
        call        = NAME "(" [ expr { "," expr } ] ")" ;
        reference   = ( "me" | "var" | "outer" ) "." NAME | "$" NAME | NAME ;
        list        = "[" [ item { "," item } ] "]" ;
        item        = literal | "-" NUMBER | "-" "inf" ;
        literal     = NUMBER | STRING | "true" | "false" | "none" | "inf" ;

    ``NUMBER`` is decimal (``3``, ``0.25``, ``.5``, ``1e-3``); ``STRING`` is
    ``"..."`` or ``'...'`` with the escapes ``\\\\ \\" \\' \\n \\t``; ``NAME`` is
    ``[A-Za-z_][A-Za-z0-9_]*``. The words ``and or not in any all count
    min_distance where true false none inf me var outer`` are reserved.

    **Precedence of** ``where``: a ``where`` clause reaches as far right as it
    can -- to the end of the expression, a closing parenthesis or a comma --
    exactly like a Python ``lambda``. So
    ``any robot where id == me.partner and distance > 2.0`` tests both
    conditions on each robot, and ``count robot where distance < 1.0 == 0``
    is the chained comparison ``distance < 1.0 == 0`` inside the clause,
    which is an error; write ``(count robot where distance < 1.0) == 0``.
    ``not`` binds looser than comparisons (``not a == b`` is ``not (a == b)``)
    and cannot be an operand (``a == not b`` is a syntax error).

Names
    ``me.FIELD``
        The robot's own state: ``id`` (id), ``x``, ``y``, ``z``, ``heading``,
        ``time`` (numbers), ``holding``, ``partner`` (id or none) and
        ``behaviour`` (str or none).
    ``$name``
        A declared parameter of the parameterised behaviour (``params``).
    ``var.name``
        A declared blackboard variable of the robot's rules (``variables``).
    bare ``NAME`` inside ``where``
        A field of the candidate object: ``id`` (id), ``type`` (str), ``x``,
        ``y``, ``z`` (numbers; none when located EVERYWHERE), ``distance``
        (2D distance to me; ``inf`` for EVERYWHERE), ``age`` (seconds since it
        was sensed or told: ``me.time - timestamp``), ``source`` (str) and
        ``everywhere`` (bool) -- or a declared attribute of the quantified
        type. A built-in field shadows an attribute of the same name. Outside
        ``where`` a bare name is an error.
    ``outer.NAME``
        In a ``where`` nested in another ``where``, a field or attribute of
        the *enclosing* candidate, one level up:
        ``any item where any robot where dist(x, y, outer.x, outer.y) < 0.5``.
    There is no other attribute access: ``x.y``, ``me.__class__`` and the
    like are errors.

Static types
    ``bool``, ``number``, ``str``, ``id`` (an object or robot id; compares with
    ``str`` and ``id``), ``point``, ``none`` and ``any`` (an attribute declared
    ``any``: accepted everywhere, checked when it runs). Attribute kinds map
    as ``str``/``type``/``message`` -> str, ``int``/``float``/``number`` ->
    number, ``bool``, ``id``, ``point``, ``any``; an unknown parameter kind is
    read as ``any``. Values read from outside -- attributes, parameters,
    variables, ``me.holding``, ``me.partner``, ``me.behaviour``, object
    coordinates -- may be none; only those may be compared with ``none``.

Semantics (evaluation never raises on a compiled condition)
    * ``any T`` over no object is false, ``all T`` true, ``count T`` is an int
      and ``min_distance T [where E]`` is the smallest ``distance`` of the
      matching objects, ``inf`` when there is none (a nan distance, from bad
      coordinates, is never the smallest).
    * Numbers are floats (``count`` gives an int). ``x / 0`` is ``inf`` with
      the signs' product sign, ``0 / 0`` is ``nan``; overflow gives ``inf``.
    * none: arithmetic or a function call with a none argument gives none;
      ``<``, ``<=``, ``>``, ``>=`` with none are false; ``==`` is true only
      for none and none, ``!=`` is its negation. In a boolean position none
      counts as false (``not answered`` holds while ``answered`` is unset).
    * Data that does not match its declared kind reads as none (a number as
      nan where none is impossible, e.g. a bad timestamp); ``==`` between
      values of different kinds is false, never an error; ``true`` is not 1.
    * ``and``/``or`` short-circuit, ``any``/``all`` stop at the first
      deciding object.
    * A registered function is called only with arguments of its declared
      kinds; an ``ArithmeticError``, ``ValueError`` or ``TypeError`` it raises
      makes the call none, and so does a result not of its declared kind.

Work counting (:class:`WorkCounter`)
    Evaluating charges bounded on-board computation: ``conditions`` grows by
    one per :meth:`Condition.evaluate` or :meth:`Condition.test` call, and
    ``objects`` by one per candidate object a quantifier examines (evaluates
    its ``where`` clause for, or measures the distance of), including those
    of nested quantifiers, and only up to where ``any``/``all`` stop. ``any T``,
    ``all T`` and ``count T`` without ``where`` examine no candidate.

Locations
    ``origin`` is the mark of the YAML scalar. For a plain or quoted scalar
    on one line (``style`` None, ``'`` or ``"``) a diagnostic at character
    ``i`` of the text is at ``origin.col + i``, plus 1 for the opening quote;
    a newline in the text (escaped ``\\n``) moves to the next line, counting
    from column 1. For block scalars (``|``, ``>``) the text starts on the line
    after the indicator, so the line is ``origin.line + 1 +`` the newlines
    before ``i`` and the column is ``block_indent + 1 +`` the column in that
    line (``block_indent`` defaults to 2). YAML folds multi-line plain,
    quoted and ``>`` scalars into one line before we see them, so there the
    column counts along the folded text: exact on its first line only.

Diagnostic codes
    ======================= =====================================================
    code                    meaning
    ======================= =====================================================
    cond-syntax             the text is not an expression of the grammar
    cond-depth              parentheses or operators nest deeper than the limit
    cond-too-long           the text is longer than ``ConditionLimits.max_length``
    cond-unknown-type       a quantifier names an object type never declared
    cond-unknown-attribute  ``me.``, ``outer.`` or a ``where`` names no such field
    cond-unknown-name       a bare name outside ``where``, or ``outer`` at the top
    cond-unknown-function   a call of a function the registry does not hold
    cond-unknown-param      ``$name`` is not a declared parameter
    cond-unknown-variable   ``var.name`` is not a declared variable
    cond-type               operands of the wrong type, or not the bool required
    cond-arity              a call with the wrong number of arguments
    ======================= =====================================================

Speed
    Closures are specialised when compiled (a comparison with a literal
    folds the literal in; static types decide where runtime guards are
    needed), so no node type is dispatched while evaluating.
    Measured with :mod:`timeit` on CPython 3.11 (a shared 2-core container),
    ``any item where distance < 0.3`` over 10 items, none within reach so
    all 10 are examined, takes 2.4-2.8 us per :meth:`Condition.test`, of
    which about 0.7 us is the fixed cost of one evaluation.
"""

from __future__ import annotations

import math
import numbers
import operator
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal, Protocol, TypeAlias, TypeVar

import numpy as np

from mapfocus.diagnostics import Diagnostics, Mark, did_you_mean
from mapfocus.errors import MapFocusError, RegistryError
from mapfocus.model.objecttypes import ObjectType, TypeRegistry
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, angle_diff
from mapfocus.model.worldobject import WorldObject

StaticType: TypeAlias = Literal["bool", "number", "str", "id", "point", "none", "any", "error"]
FunctionKind: TypeAlias = Literal["number", "str", "id", "bool", "any"]
Expect: TypeAlias = Literal["bool", "number"] | None
QuantifierKind: TypeAlias = Literal["any", "all", "count", "min_distance"]
DottedBase: TypeAlias = Literal["me", "var", "outer"]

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
    "cond-type": "operands of the wrong type, or not the bool required",
    "cond-arity": "a call with the wrong number of arguments",
}

KEYWORDS = frozenset({
    "and", "or", "not", "in", "any", "all", "count", "min_distance", "where",
    "true", "false", "none", "inf", "me", "var", "outer",
})
QUANTIFIERS = ("any", "all", "count", "min_distance")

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
FUNCTION_KINDS: tuple[FunctionKind, ...] = ("number", "str", "id", "bool", "any")

_NO_NAMES: Mapping[str, str] = MappingProxyType({})
_NO_VALUES: Mapping[str, Any] = MappingProxyType({})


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


# ==== functions ================================================================================
F = TypeVar("F", bound=Callable[..., Any])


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


class FunctionRegistry:
    """Named functions of the language, each with typed parameters.

    >>> reg = DEFAULT_FUNCTIONS.copy()
    >>> @reg.register("sq", params=("number",), returns="number")
    ... def sq(x):
    ...     "The square of x."
    ...     return x * x
    >>> reg.get("sq").params, "sq" in DEFAULT_FUNCTIONS
    (('number',), False)
    """

    def __init__(self, functions: Iterable[Function] = ()) -> None:
        self._functions: dict[str, Function] = {}
        for f in functions:
            self.add(f)

    def add(self, function: Function) -> None:
        """Add ``function``; its name must be a free, non-reserved identifier."""
        name = function.name
        if not _NAME_RE.match(name) or name in KEYWORDS:
            raise RegistryError(f"function name {name!r} is not a usable identifier")
        if name in self._functions:
            raise RegistryError(f"function '{name}' is already registered")
        bad = [k for k in (*function.params, function.returns) if k not in FUNCTION_KINDS]
        if bad:
            raise RegistryError(f"function '{name}': kinds must be among {FUNCTION_KINDS}")
        if function.variadic and not function.params:
            raise RegistryError(f"variadic function '{name}' needs at least one parameter")
        self._functions[name] = function

    def register(self, name: str, *, params: Sequence[FunctionKind], returns: FunctionKind,
                 variadic: bool = False) -> Callable[[F], F]:
        """Decorator registering ``fn`` as ``name``; its docstring documents it."""

        def deco(fn: F) -> F:
            doc = (fn.__doc__ or "").strip()
            self.add(Function(name, tuple(params), returns, fn, variadic, doc))
            return fn

        return deco

    def get(self, name: str) -> Function | None:
        return self._functions.get(name)

    def names(self) -> list[str]:
        return sorted(self._functions)

    def copy(self) -> FunctionRegistry:
        return FunctionRegistry(self._functions.values())

    def __contains__(self, name: object) -> bool:
        return name in self._functions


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

    @reg.register("startswith", params=("str", "str"), returns="bool")
    def startswith(s: str, prefix: str) -> bool:
        """True when s starts with prefix, e.g. startswith(source, "robot:")."""
        return s.startswith(prefix)

    return reg


#: The builtin functions; copy it to add your own (see :class:`FunctionRegistry`).
DEFAULT_FUNCTIONS = _builtins()


# ==== tokens ===================================================================================
TokenKind: TypeAlias = Literal["num", "str", "name", "kw", "param", "op", "end", "error"]


@dataclass(frozen=True, slots=True)
class Token:
    """A lexeme at character ``pos``; ``text`` is the message for ``error``."""

    kind: TokenKind
    text: str
    pos: int
    value: float | str | None = None


_NUMBER_RE = re.compile(r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_IDENT_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_OPS2 = ("<=", ">=", "==", "!=")
_OPS1 = "<>+-*/()[],."
_SPACE = " \t\r\n"
_ESCAPES = {"\\": "\\", '"': '"', "'": "'", "n": "\n", "t": "\t"}
#: Characters people reach for from other languages, and what to write instead.
_MISTAKES = {"=": "use '==' to compare", "!": "use 'not'", "&": "use 'and'", "|": "use 'or'",
             "%": "there is no '%'; the operators are + - * /",
             "^": "there is no power operator; use sqrt, hypot or multiplication"}


def tokenize(text: str) -> list[Token]:
    """The tokens of ``text``, ending with an ``end`` or an ``error`` token.

    >>> [(t.kind, t.text) for t in tokenize("me.x >= 1.5e1")]
    [('kw', 'me'), ('op', '.'), ('name', 'x'), ('op', '>='), ('num', '1.5e1'), ('end', '')]
    """
    out: list[Token] = []
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch in _SPACE:
            i += 1
            continue
        tok = _next_token(text, i)
        out.append(tok)
        if tok.kind == "error":
            return out
        i = tok.pos + len(tok.text)
    out.append(Token("end", "", n))
    return out


def _next_token(text: str, i: int) -> Token:
    ch = text[i]
    if ch.isascii() and (ch.isdigit() or (ch == "." and text[i + 1: i + 2].isdigit())):
        return _number(text, i)
    if ch.isascii() and (ch.isalpha() or ch == "_"):
        word = _IDENT_RE.match(text, i)
        assert word is not None  # guaranteed by the first character
        return Token("kw" if word.group() in KEYWORDS else "name", word.group(), i)
    if ch == "$":
        word = _IDENT_RE.match(text, i + 1)
        if word is None:
            return Token("error", "'$' must be followed by a parameter name", i)
        return Token("param", text[i: word.end()], i, word.group())
    if ch in "\"'":
        return _string(text, i)
    if text[i: i + 2] in _OPS2:
        return Token("op", text[i: i + 2], i)
    if ch in _OPS1:
        return Token("op", ch, i)
    hint = _MISTAKES.get(ch)
    return Token("error", f"unexpected character {ch!r}" + (f"; {hint}" if hint else ""), i)


def _number(text: str, i: int) -> Token:
    m = _NUMBER_RE.match(text, i)
    assert m is not None  # the caller saw a digit, or '.' and a digit
    after = text[m.end(): m.end() + 1]
    if after.isascii() and (after.isalnum() or after == "_"):
        return Token("error", f"a number cannot run into {after!r}", m.end())
    # float() of a string the regex proved decimal: a conversion, not code.
    return Token("num", m.group(), i, float(m.group()))


def _string(text: str, i: int) -> Token:
    quote, j, chars = text[i], i + 1, []
    while j < len(text) and text[j] != quote:
        ch = text[j]
        if ch == "\n":
            break
        if ch == "\\":
            esc = _ESCAPES.get(text[j + 1: j + 2])
            if esc is None:
                return Token("error", "unknown escape; use \\\\ \\\" \\' \\n or \\t", j)
            chars.append(esc)
            j += 2
            continue
        chars.append(ch)
        j += 1
    if j >= len(text) or text[j] != quote:
        return Token("error", f"unterminated string (no closing {quote!r})", i)
    return Token("str", text[i: j + 1], i, "".join(chars))


# ==== syntax tree ==============================================================================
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
    value: float | str | bool | None


@dataclass(frozen=True, slots=True)
class Name(Expr):
    name: str


@dataclass(frozen=True, slots=True)
class Dotted(Expr):
    """``me.NAME``, ``var.NAME`` or ``outer.NAME``; ``pos`` is at NAME."""

    base: DottedBase
    name: str


@dataclass(frozen=True, slots=True)
class ParamRef(Expr):
    name: str


@dataclass(frozen=True, slots=True)
class Unary(Expr):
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
    negated: bool
    operand: Expr
    items: tuple[Const, ...]

    def children(self) -> tuple[Expr, ...]:
        return (self.operand, *self.items)

    def __post_init__(self) -> None:
        self._set_height()


@dataclass(frozen=True, slots=True)
class Call(Expr):
    name: str
    args: tuple[Expr, ...]

    def children(self) -> tuple[Expr, ...]:
        return self.args

    def __post_init__(self) -> None:
        self._set_height()


@dataclass(frozen=True, slots=True)
class Quantifier(Expr):
    """``any|all|count|min_distance TYPE [where E]``; ``pos`` is at TYPE."""

    kind: QuantifierKind
    type_name: str
    where: Expr | None

    def children(self) -> tuple[Expr, ...]:
        return () if self.where is None else (self.where,)

    def __post_init__(self) -> None:
        self._set_height()


# ==== parser ===================================================================================
@dataclass(frozen=True)
class _Problem:
    pos: int
    code: str
    message: str
    hint: str | None = None


class ConditionSyntaxError(MapFocusError, ValueError):
    """:func:`parse` met text outside the grammar (compiling reports it instead)."""


class _ParseError(Exception):
    """Stops the parser at its (single) syntax error."""

    def __init__(self, problem: _Problem) -> None:
        super().__init__(problem.message)
        self.problem = problem


_COMPARE_OPS = ("<", "<=", ">", ">=", "==", "!=")
_CMP_BP = 4
_INFIX_BP: Mapping[str, int] = {
    "or": 1, "and": 2, **dict.fromkeys(_COMPARE_OPS, _CMP_BP), "in": _CMP_BP,
    "+": 5, "-": 5, "*": 6, "/": 6,
}
_NOT_BP = 2  # the operand of `not` stops at `and`/`or`
_NEG_BP = 6  # the operand of unary minus stops at `*`/`/`
_LITERAL_WORDS: Mapping[str, float | bool | None] = {
    "true": True, "false": False, "none": None, "inf": math.inf,
}


# Keyword text -> its literal type, so the parser needs no casts.
_QUANTIFIER_KINDS: Mapping[str, QuantifierKind] = {
    "any": "any", "all": "all", "count": "count", "min_distance": "min_distance"}
_DOTTED_BASES: Mapping[str, DottedBase] = {"me": "me", "var": "var", "outer": "outer"}


def _describe(tok: Token) -> str:
    return "the end of the expression" if tok.kind == "end" else f"'{tok.text}'"


class _Parser:
    """A Pratt parser: one ``expr`` frame (plus one ``nud``) per nesting level."""

    def __init__(self, text: str, limits: ConditionLimits) -> None:
        self.toks = tokenize(text)
        self.i = 0
        self.depth = 0
        self.max_depth = limits.max_depth
        self.in_where = 0

    def parse(self) -> Expr:
        if self.peek().kind == "end":
            raise self.fail(self.peek(), "the condition is empty")
        node = self.expr(0)
        tok = self.peek()
        if tok.kind != "end":
            raise self.fail(tok, *self._leftover(tok))
        return node

    def _leftover(self, tok: Token) -> tuple[str, str | None]:
        if tok.text == ".":
            return ("'.' may only follow me, var or outer: there is no other attribute access",
                    None)
        if tok.text == "(":
            return ("only a function name can be called", None)
        return (f"unexpected {_describe(tok)} after a complete expression",
                "is an operator (and, or, ==, +, ...) missing?")

    # -- tokens --------------------------------------------------------------------------------
    def peek(self, k: int = 0) -> Token:
        return self.toks[min(self.i + k, len(self.toks) - 1)]

    def advance(self) -> Token:
        tok = self.peek()
        if tok.kind == "error":
            raise _ParseError(_Problem(tok.pos, "cond-syntax", tok.text))
        self.i += 1
        return tok

    def expect(self, text: str, what: str) -> Token:
        tok = self.peek()
        if tok.text != text or tok.kind not in ("op", "kw"):
            raise self.fail(tok, f"expected {what}, got {_describe(tok)}")
        return self.advance()

    def fail(self, tok: Token, message: str, hint: str | None = None) -> _ParseError:
        if tok.kind == "error":  # a lexical error where the parser stopped wins
            return _ParseError(_Problem(tok.pos, "cond-syntax", tok.text))
        return _ParseError(_Problem(tok.pos, "cond-syntax", message, hint))

    def checked(self, node: Expr) -> Expr:
        if node.height > self.max_depth:
            raise _ParseError(_Problem(node.pos, "cond-depth",
                                        f"the expression nests deeper than {self.max_depth} "
                                        "levels", "split it into simpler conditions"))
        return node

    # -- Pratt loop ------------------------------------------------------------------------------
    def expr(self, bp: int) -> Expr:
        self.depth += 1
        if self.depth > self.max_depth:
            raise _ParseError(_Problem(self.peek().pos, "cond-depth",
                                        f"parentheses or operators nest deeper than "
                                        f"{self.max_depth} levels",
                                        "split it into simpler conditions"))
        left = self.nud(self.advance(), bp)
        compared = False
        while (lbp := self._infix_bp()) > bp:
            if lbp == _CMP_BP and compared:
                raise self.fail(self.peek(), "comparisons do not chain", self._chain_hint())
            left = self.checked(self.led(left, lbp))
            compared = lbp == _CMP_BP
        self.depth -= 1
        return left

    def _chain_hint(self) -> str:
        if self.in_where:
            return ("a 'where' clause reaches to the end of the expression: put the quantifier "
                    "in parentheses, e.g. '(count robot where distance < 1.0) == 0'")
        return "write 'a < b and b < c', or add parentheses"

    def _infix_bp(self) -> int:
        tok = self.peek()
        if tok.kind == "kw" and tok.text == "not" and self.peek(1).text == "in":
            return _CMP_BP
        if tok.kind not in ("op", "kw"):
            return 0
        return _INFIX_BP.get(tok.text, 0)

    # -- prefix positions ------------------------------------------------------------------------
    def nud(self, tok: Token, bp: int) -> Expr:
        if tok.kind == "num" or tok.kind == "str":
            return Const(tok.pos, tok.pos, tok.value)
        if tok.kind == "param":
            return ParamRef(tok.pos, tok.pos, str(tok.value))
        if tok.kind == "name":
            return self.call(tok) if self.peek().text == "(" else Name(tok.pos, tok.pos, tok.text)
        if tok.kind == "kw":
            return self.keyword(tok, bp)
        if tok.text == "(":
            inner = self.expr(0)
            self.expect(")", f"')' to close the '(' at character {tok.pos + 1}")
            return inner
        if tok.text == "-":
            return self.checked(Unary(tok.pos, tok.pos, "-", self.expr(_NEG_BP)))
        if tok.text == "[":
            raise self.fail(tok, "a list [...] may only follow 'in'")
        raise self.fail(tok, f"expected an expression, got {_describe(tok)}")

    def keyword(self, tok: Token, bp: int) -> Expr:
        word = tok.text
        if word in _LITERAL_WORDS:
            return Const(tok.pos, tok.pos, _LITERAL_WORDS[word])
        if word == "not":
            if bp > _NOT_BP:
                raise self.fail(tok, "'not' cannot be an operand here",
                                "put it in parentheses: 'a == (not b)'")
            return self.checked(Unary(tok.pos, tok.pos, "not", self.expr(_NOT_BP)))
        if word in QUANTIFIERS:
            return self.quantifier(tok)
        if word in _DOTTED_BASES:
            return self.dotted(tok)
        raise self.fail(tok, f"expected an expression, got {_describe(tok)}")

    def dotted(self, tok: Token) -> Expr:
        base = _DOTTED_BASES[tok.text]
        if self.peek().text != ".":
            what = {"me": "a field of mine", "var": "a variable name",
                    "outer": "a field of the enclosing object"}[base]
            raise self.fail(self.peek(), f"'{base}' must be followed by '.' and {what}")
        self.advance()
        name = self.peek()
        if name.kind != "name":
            raise self.fail(name, f"expected a name after '{base}.', got {_describe(name)}")
        self.advance()
        return Dotted(name.pos, tok.pos, base, name.text)

    def quantifier(self, tok: Token) -> Expr:
        kind = _QUANTIFIER_KINDS[tok.text]
        tname = self.peek()
        if tname.kind != "name":
            raise self.fail(tname, f"expected an object type after '{kind}', got "
                                   f"{_describe(tname)}")
        self.advance()
        where = None
        if self.peek().kind == "kw" and self.peek().text == "where":
            self.advance()
            self.in_where += 1
            where = self.expr(0)
            self.in_where -= 1
        return self.checked(Quantifier(tname.pos, tok.pos, kind, tname.text, where))

    def call(self, name: Token) -> Expr:
        self.advance()  # "("
        args: list[Expr] = []
        if self.peek().text != ")":
            args.append(self.expr(0))
            while self.peek().text == ",":
                self.advance()
                args.append(self.expr(0))
        self.expect(")", f"',' or ')' in the call of '{name.text}'")
        return self.checked(Call(name.pos, name.pos, name.text, tuple(args)))

    # -- infix positions -------------------------------------------------------------------------
    def led(self, left: Expr, lbp: int) -> Expr:
        tok = self.advance()
        if tok.text in ("and", "or"):
            right = self.expr(lbp)
            op: Literal["and", "or"] = "and" if tok.text == "and" else "or"
            if isinstance(left, BoolOp) and left.op == op:  # flatten: same meaning, less depth
                return BoolOp(left.pos, left.start, op, (*left.operands, right))
            return BoolOp(tok.pos, left.start, op, (left, right))
        if tok.text in ("in", "not"):
            return self.in_list(left, tok)
        right = self.expr(lbp)
        return Binary(tok.pos, left.start, tok.text, left, right)

    def in_list(self, left: Expr, tok: Token) -> Expr:
        negated = tok.text == "not"
        if negated:
            self.advance()  # "in"
        self.expect("[", "'[' (a list of literals) after 'in'")
        items: list[Const] = []
        if self.peek().text != "]":
            items.append(self.list_item())
            while self.peek().text == ",":
                self.advance()
                items.append(self.list_item())
        self.expect("]", "',' or ']' in the list")
        return InList(tok.pos, left.start, negated, left, tuple(items))

    def list_item(self) -> Const:
        tok = self.advance()
        if tok.kind in ("num", "str") or (tok.kind == "kw" and tok.text in _LITERAL_WORDS):
            value = tok.value if tok.kind != "kw" else _LITERAL_WORDS[tok.text]
            return Const(tok.pos, tok.pos, value)
        nxt = self.peek()
        if tok.text == "-" and (nxt.kind == "num" or nxt.text == "inf"):
            self.advance()
            value = math.inf if nxt.text == "inf" else nxt.value
            assert isinstance(value, float)
            return Const(tok.pos, tok.pos, -value)
        raise self.fail(tok, "a list after 'in' holds literals only "
                             "(numbers, strings, true, false, none)")


def parse(text: str, limits: ConditionLimits = DEFAULT_LIMITS) -> Expr:
    """The syntax tree of ``text``; raises :class:`ConditionSyntaxError` at the
    first syntax error.

    (:func:`compile_condition` is the checked entry point; this is for tools.)

    >>> parse("a + b * c")  # doctest: +NORMALIZE_WHITESPACE
    Binary(pos=2, start=0, op='+', left=Name(pos=0, start=0, name='a'),
           right=Binary(pos=6, start=4, op='*', left=Name(pos=4, start=4, name='b'),
                        right=Name(pos=8, start=8, name='c')))
    """
    try:
        return _Parser(text, limits).parse()
    except _ParseError as exc:
        p = exc.problem
        raise ConditionSyntaxError(f"{p.code} at character {p.pos}: {p.message}") from None


# ==== static checker: syntax tree -> typed tree =================================================
@dataclass(frozen=True, slots=True)
class Ref:
    """What a name reads: ``source`` is object, outer, me, var or param;
    ``kind`` is ``field`` for a built-in field, else the declared kind."""

    source: Literal["object", "outer", "me", "var", "param"]
    name: str
    kind: str


@dataclass(frozen=True, slots=True)
class Typed:
    """A checked node: its static type, whether it may be none at run time,
    its checked children (in syntax order) and what a name or call resolved to."""

    node: Expr
    type: StaticType
    nullable: bool
    children: tuple[Typed, ...] = ()
    ref: Ref | Function | None = None


@dataclass(frozen=True)
class _Scope:
    """The candidate object of one ``where``: ``otype`` None when its type is unknown."""

    type_name: str
    otype: ObjectType | None
    parent: _Scope | None


_FAMILY: Mapping[str, str] = {"str": "s", "id": "s", "number": "n", "bool": "b", "point": "p"}
_ACCEPTS: Mapping[FunctionKind, frozenset[str]] = {
    "number": frozenset({"number"}), "str": frozenset({"str", "id"}),
    "id": frozenset({"str", "id"}), "bool": frozenset({"bool"}),
    "any": frozenset({"number", "str", "id", "bool", "point"}),
}


def _kind_type(kind: str) -> StaticType:
    return KIND_TYPES.get(kind, "any")


def _lenient(t: StaticType) -> bool:
    """Types that pass every check: unknown until run time, or already reported."""
    return t in ("any", "error")


class _Checker:
    def __init__(self, types: TypeRegistry, functions: FunctionRegistry,
                 params: Mapping[str, str], variables: Mapping[str, str]) -> None:
        self.types, self.functions = types, functions
        self.params, self.variables = params, variables
        self.problems: list[_Problem] = []
        self.types_used: set[str] = set()
        self.params_used: set[str] = set()
        self.variables_used: set[str] = set()

    def error(self, pos: int, code: str, message: str, hint: str | None = None) -> None:
        self.problems.append(_Problem(pos, code, message, hint))

    def check(self, node: Expr, scope: _Scope | None) -> Typed:
        match node:
            case Const():
                return self.literal(node)
            case Name():
                return self.name(node, scope)
            case Dotted():
                return self.dotted(node, scope)
            case ParamRef():
                return self.param(node)
            case Unary():
                return self.unary(node, scope)
            case BoolOp():
                return self.bool_op(node, scope)
            case Binary():
                return self.binary(node, scope)
            case InList():
                return self.in_list(node, scope)
            case Call():
                return self.call(node, scope)
            case Quantifier():
                return self.quantifier(node, scope)
        raise AssertionError(f"unchecked node {node!r}")  # pragma: no cover

    # -- leaves ----------------------------------------------------------------------------------
    def literal(self, node: Const) -> Typed:
        v = node.value
        t: StaticType = ("none" if v is None else "bool" if isinstance(v, bool)
                         else "str" if isinstance(v, str) else "number")
        return Typed(node, t, v is None)

    def name(self, node: Name, scope: _Scope | None) -> Typed:
        if scope is None:
            self.error(node.pos, "cond-unknown-name", *self._top_name_help(node.name))
            return Typed(node, "error", True)
        found = self.resolve(node.name, scope, "object")
        if found is not None:
            return Typed(node, found[0], found[1], ref=found[2])
        if scope.otype is not None:  # an unknown type was reported already
            self.error(node.pos, "cond-unknown-attribute",
                       f"type '{scope.type_name}' has no field or attribute '{node.name}'",
                       self._attribute_hint(node.name, scope))
        return Typed(node, "error", True)

    def _top_name_help(self, name: str) -> tuple[str, str | None]:
        """Message and hint for a bare name outside any ``where``."""
        msg = f"unknown name '{name}'"
        if name.lower() in _LITERAL_WORDS:
            return msg, f"write '{name.lower()}' (keywords are lower case)"
        if name in self.params:
            return msg, f"a parameter is written '${name}'"
        if name in self.variables:
            return msg, f"a variable is written 'var.{name}'"
        if name in self.functions:
            return msg, f"'{name}' is a function: call it as {name}(...)"
        if name in OBJECT_FIELDS or any(name in t.attributes
                                        for t in self.types.object_types.values()):
            hint = f"e.g. 'any item where {name} ...'"
            if name in ME_FIELDS:
                hint += f", or 'me.{name}' for mine"
            return (f"'{name}' is a field of a candidate object: it exists only inside "
                    "'where'", hint)
        return msg, did_you_mean(name, [*KEYWORDS, *ME_FIELDS]) or (
            "names are me.FIELD, $param, var.NAME, or fields inside 'where'")

    def _attribute_hint(self, name: str, scope: _Scope) -> str | None:
        outer = scope.parent
        if outer is not None and self.resolve(name, outer, "outer") is not None:
            return f"to use the enclosing {outer.type_name}'s '{name}', write 'outer.{name}'"
        assert scope.otype is not None
        return did_you_mean(name, [*OBJECT_FIELDS, *scope.otype.attributes])

    def resolve(self, name: str, scope: _Scope, source: Literal["object", "outer"]
                ) -> tuple[StaticType, bool, Ref] | None:
        """Type, nullability and reference of a field or attribute of ``scope``."""
        if name in OBJECT_FIELDS:
            t, nullable, _ = OBJECT_FIELDS[name]
            return t, nullable, Ref(source, name, "field")
        if scope.otype is None:  # unknown type: stay silent, the type is reported
            return "error", True, Ref(source, name, "any")
        spec = scope.otype.attributes.get(name)
        if spec is None:
            return None
        return _kind_type(spec.kind), True, Ref(source, name, spec.kind)

    def dotted(self, node: Dotted, scope: _Scope | None) -> Typed:
        if node.base == "me":
            return self.me_field(node)
        if node.base == "var":
            return self.variable(node)
        if scope is None or scope.parent is None:
            self.error(node.start, "cond-unknown-name",
                       "'outer' names the candidate of an enclosing 'where'; there is none here",
                       "use 'outer.' only in a 'where' nested inside another 'where'")
            return Typed(node, "error", True)
        found = self.resolve(node.name, scope.parent, "outer")
        if found is None:
            assert scope.parent.otype is not None
            self.error(node.pos, "cond-unknown-attribute",
                       f"type '{scope.parent.type_name}' has no field or attribute "
                       f"'{node.name}'",
                       did_you_mean(node.name, [*OBJECT_FIELDS, *scope.parent.otype.attributes]))
            return Typed(node, "error", True)
        return Typed(node, found[0], found[1], ref=found[2])

    def me_field(self, node: Dotted) -> Typed:
        spec = ME_FIELDS.get(node.name)
        if spec is None:
            self.error(node.pos, "cond-unknown-attribute", f"me has no field '{node.name}'",
                       did_you_mean(node.name, ME_FIELDS)
                       or f"my fields are {', '.join(ME_FIELDS)}")
            return Typed(node, "error", True)
        return Typed(node, spec[0], spec[1], ref=Ref("me", node.name, "field"))

    def variable(self, node: Dotted) -> Typed:
        kind = self.variables.get(node.name)
        if kind is None:
            hint = did_you_mean(node.name, self.variables) or (
                f"declared variables: {', '.join(sorted(self.variables))}" if self.variables
                else "no variables are declared")
            self.error(node.pos, "cond-unknown-variable", f"unknown variable '{node.name}'",
                       hint)
            return Typed(node, "error", True)
        self.variables_used.add(node.name)
        return Typed(node, _kind_type(kind), True, ref=Ref("var", node.name, kind))

    def param(self, node: ParamRef) -> Typed:
        kind = self.params.get(node.name)
        if kind is None:
            hint = did_you_mean(node.name, self.params) or (
                f"declared parameters: {', '.join(sorted(self.params))}" if self.params
                else "this condition has no parameters")
            self.error(node.pos, "cond-unknown-param", f"unknown parameter '${node.name}'", hint)
            return Typed(node, "error", True)
        self.params_used.add(node.name)
        return Typed(node, _kind_type(kind), True, ref=Ref("param", node.name, kind))

    # -- operators -------------------------------------------------------------------------------
    def want_bool(self, t: Typed, what: str) -> None:
        if t.type != "bool" and not _lenient(t.type):
            self.error(t.node.start, "cond-type", f"{what} needs a bool, got {t.type}")

    def unary(self, node: Unary, scope: _Scope | None) -> Typed:
        x = self.check(node.operand, scope)
        if node.op == "not":
            self.want_bool(x, "'not'")
            return Typed(node, "bool", False, (x,))
        if x.type != "number" and not _lenient(x.type):
            self.error(x.node.start, "cond-type", f"unary '-' needs a number, got {x.type}")
        return Typed(node, "number", x.nullable or x.type == "any", (x,))

    def bool_op(self, node: BoolOp, scope: _Scope | None) -> Typed:
        xs = tuple(self.check(x, scope) for x in node.operands)
        for x in xs:
            self.want_bool(x, f"'{node.op}'")
        return Typed(node, "bool", False, xs)

    def binary(self, node: Binary, scope: _Scope | None) -> Typed:
        a, b = self.check(node.left, scope), self.check(node.right, scope)
        if node.op in ("==", "!="):
            self.check_equality(node, a, b)
            return Typed(node, "bool", False, (a, b))
        if node.op in _COMPARE_OPS:
            self.check_order(node, a, b)
            return Typed(node, "bool", False, (a, b))
        if not all(x.type == "number" or _lenient(x.type) for x in (a, b)):
            self.error(node.pos, "cond-type",
                       f"'{node.op}' needs numbers, got {a.type} and {b.type}")
        nullable = any(x.nullable or x.type == "any" for x in (a, b))
        return Typed(node, "number", nullable, (a, b))

    def check_equality(self, node: Expr, a: Typed, b: Typed) -> None:
        problem = _equality_problem(a, b)
        if problem:
            op = node.op if isinstance(node, Binary) else "in"
            self.error(node.pos, "cond-type", f"'{op}' {problem}")

    def check_order(self, node: Binary, a: Typed, b: Typed) -> None:
        if _lenient(a.type) or _lenient(b.type):
            return
        if "none" in (a.type, b.type):
            self.error(node.pos, "cond-type", f"'{node.op}' cannot order none "
                       "(it would always be false)", "test 'x != none' instead")
        elif a.type not in ("number", "str", "id") or _FAMILY[a.type] != _FAMILY[b.type]:
            self.error(node.pos, "cond-type",
                       f"'{node.op}' compares numbers or strings, got {a.type} and {b.type}")

    def in_list(self, node: InList, scope: _Scope | None) -> Typed:
        x = self.check(node.operand, scope)
        items = tuple(self.literal(i) for i in node.items)
        for item in items:
            problem = _equality_problem(x, item)
            if problem:
                self.error(item.node.pos, "cond-type", f"'in' list item: {problem}")
        return Typed(node, "bool", False, (x, *items))

    def call(self, node: Call, scope: _Scope | None) -> Typed:
        args = tuple(self.check(a, scope) for a in node.args)
        fn = self.functions.get(node.name)
        if fn is None:
            hint = did_you_mean(node.name, self.functions.names()) or (
                f"functions: {', '.join(self.functions.names())}")
            self.error(node.pos, "cond-unknown-function", f"unknown function '{node.name}'",
                       hint)
            return Typed(node, "error", True, args)
        n, want = len(args), len(fn.params)
        if n < want or (n > want and not fn.variadic):
            self.error(node.pos, "cond-arity",
                       f"'{fn.name}' takes {fn.arity_text()}, got {n}")
        for i, arg in enumerate(args):
            if i < want or fn.variadic:
                self.check_argument(fn, i, fn.params[min(i, want - 1)], arg)
        return Typed(node, _kind_type(fn.returns), True, args, fn)

    def check_argument(self, fn: Function, i: int, kind: FunctionKind, arg: Typed) -> None:
        if _lenient(arg.type) or arg.type in _ACCEPTS[kind]:
            return
        got = "none (functions never receive none)" if arg.type == "none" else arg.type
        self.error(arg.node.start, "cond-type",
                   f"argument {i + 1} of '{fn.name}' must be {kind}, got {got}")

    def quantifier(self, node: Quantifier, scope: _Scope | None) -> Typed:
        otype = self.types.object_types.get(node.type_name)
        if otype is None:
            self.error(node.pos, "cond-unknown-type", f"unknown object type '{node.type_name}'",
                       did_you_mean(node.type_name, self.types.object_types)
                       or f"declared types: {', '.join(sorted(self.types.object_types))}")
        else:
            self.types_used.add(node.type_name)
        kids: tuple[Typed, ...] = ()
        if node.where is not None:
            body = self.check(node.where, _Scope(node.type_name, otype, scope))
            self.want_bool(body, "'where'")
            kids = (body,)
        t: StaticType = "bool" if node.kind in ("any", "all") else "number"
        return Typed(node, t, False, kids)


def _a(word: str) -> str:
    return f"{'an' if word[0] in 'aeiou' else 'a'} {word}"


def _equality_problem(a: Typed, b: Typed) -> str | None:
    """Why ``a == b`` is a mistake, or None when it is a sensible test."""
    if _lenient(a.type) or _lenient(b.type):
        return None
    for x, y in ((a, b), (b, a)):
        if y.type == "none":
            return None if x.nullable else f"compares {_a(x.type)} that is never none with none"
    if _FAMILY[a.type] != _FAMILY[b.type]:
        return f"compares {_a(a.type)} with {_a(b.type)}, which are never equal"
    return None


# ==== run-time values ==========================================================================
# Every compiled closure returns the run-time form of its static type, or None:
# number -> float (count -> int), str/id -> str, bool -> bool, point -> 3-tuple of
# floats, any -> the raw value. The readers of outside data establish this, so the
# operators can use Python's own operations without guards where the static
# types make that safe.
Fn: TypeAlias = Callable[["_Ctx", Any, Any], Any]
_INF = math.inf
_NAN = math.nan
_NP_BOOL = np.bool_


def _num(v: object) -> float | None:
    """A float for a real number (not a bool), else None; huge ints become inf."""
    if type(v) is float:
        return v
    if isinstance(v, bool | _NP_BOOL) or not isinstance(v, numbers.Real):
        return None
    try:
        return float(v)
    except OverflowError:  # an int beyond float range
        big: Any = v
        return _INF if big > 0 else -_INF
    except (TypeError, ValueError):  # a Real subclass that refuses float()
        return None


def _num_nn(v: object) -> float:
    x = _num(v)
    return _NAN if x is None else x


def _str(v: object) -> str | None:
    if type(v) is str:
        return v
    # A str subclass could override ==; a plain copy cannot.
    return str.__str__(v) if isinstance(v, str) else None


def _str_nn(v: object) -> str:
    s = _str(v)
    return "" if s is None else s


def _bool(v: object) -> bool | None:
    if type(v) is bool:
        return v
    return bool(v) if isinstance(v, _NP_BOOL) else None


def _point(v: object) -> tuple[float, float, float] | None:
    if not isinstance(v, tuple | list) or len(v) not in (2, 3):
        return None
    xs: list[float] = []
    for c in v:
        x = _num(c)
        if x is None:
            return None
        xs.append(x)
    return (xs[0], xs[1], xs[2] if len(xs) == 3 else 0.0)


def _raw(v: object) -> object:
    return v


_NORMALIZERS: Mapping[StaticType, Callable[[Any], Any]] = {
    "number": _num, "str": _str, "id": _str, "bool": _bool, "point": _point, "any": _raw,
    "none": _raw, "error": _raw,
}


def _truth(v: object) -> bool:
    """Only true is true: none, and any value of another kind, count as false."""
    return v is True or (isinstance(v, _NP_BOOL) and bool(v))


def _eq(a: object, b: object) -> bool:
    """``==`` on values of unknown kinds: equal only within one kind."""
    if a is None or b is None:
        return a is None and b is None
    na, nb = _num(a), _num(b)
    if na is not None or nb is not None:
        return na == nb
    sa, sb = _str(a), _str(b)
    if sa is not None or sb is not None:
        return sa == sb
    ba, bb = _bool(a), _bool(b)
    if ba is not None or bb is not None:
        return ba is bb
    pa, pb = _point(a), _point(b)
    return pa is not None and pa == pb


def _order(op: Callable[[Any, Any], bool], a: object, b: object) -> bool:
    """``<`` and friends on values of unknown kinds: false across kinds."""
    na, nb = _num(a), _num(b)
    if na is not None and nb is not None:
        return op(na, nb)
    sa, sb = _str(a), _str(b)
    return sa is not None and sb is not None and op(sa, sb)


def _div(a: float, b: float) -> float:
    try:
        return a / b
    except ZeroDivisionError:
        if a != a or a == 0:
            return _NAN
        return math.copysign(_INF, a) * math.copysign(1.0, b)


class _Ctx:
    """What one evaluation reads, with my position normalised once, not per object.

    ``with_state=False`` (a condition that reads nothing of my state, see
    :attr:`_Compiler.reads_state`) skips reading the view's state: then
    ``state``, ``mx``, ``my`` and ``time`` stay unset, so that a closure
    reading them would fail loudly rather than read a made-up value.
    """

    __slots__ = ("counter", "mx", "my", "state", "time", "view")

    def __init__(self, view: ConditionView, counter: WorkCounter | None,
                 with_state: bool = True) -> None:
        self.view, self.counter = view, counter
        if with_state:
            state = self.state = view.state
            pose = state.pose
            self.mx, self.my, self.time = _num_nn(pose.x), _num_nn(pose.y), _num_nn(state.time)


# -- readers of the candidate object (``o``) ------------------------------------------------------
def _distance(c: _Ctx, o: Any, u: Any) -> float:
    """2D distance from me, computed exactly as :func:`~mapfocus.model.space.distance2d`."""
    loc = o.location
    if loc is EVERYWHERE:
        return _INF
    try:
        dx, dy = loc.x - c.mx, loc.y - c.my
        return math.sqrt(dx * dx + dy * dy)
    except (TypeError, ValueError, OverflowError):  # coordinates that are not plain floats
        x, y = _num(loc.x), _num(loc.y)
        if x is None or y is None:
            return _NAN
        dx, dy = x - c.mx, y - c.my
        return math.sqrt(dx * dx + dy * dy)


def _coordinate(index: int) -> Fn:
    def read(c: _Ctx, o: Any, u: Any) -> float | None:
        loc = o.location
        return None if loc is EVERYWHERE else _num(loc[index])

    return read


#: Object fields whose value depends on my state (pose, clock), not the object alone.
_STATE_RELATIVE_FIELDS = frozenset({"distance", "age"})
_OBJECT_FIELD_READERS: Mapping[str, Fn] = {
    "id": lambda c, o, u: _str_nn(o.id),
    "type": lambda c, o, u: _str_nn(o.type),
    "x": _coordinate(0),
    "y": _coordinate(1),
    "z": _coordinate(2),
    "distance": _distance,
    "age": lambda c, o, u: c.time - _num_nn(o.timestamp),
    "source": lambda c, o, u: _str_nn(o.source),
    "everywhere": lambda c, o, u: o.location is EVERYWHERE,
}
_ME_READERS: Mapping[str, Fn] = {
    "id": lambda c, o, u: _str_nn(c.state.robot_id),
    "x": lambda c, o, u: c.mx,
    "y": lambda c, o, u: c.my,
    "z": lambda c, o, u: _num_nn(c.state.pose.z),
    "heading": lambda c, o, u: _num_nn(c.state.heading),
    "time": lambda c, o, u: c.time,
    "holding": lambda c, o, u: _str(c.state.held_item),
    "partner": lambda c, o, u: _str(c.state.partner),
    "behaviour": lambda c, o, u: _str(c.state.behaviour),
}

# Closures for `f(...) OP constant`, the commonest shape (`distance < 0.3`).
_CONST_RIGHT: Mapping[str, Callable[[Fn, Any], Fn]] = {
    "<": lambda f, k: lambda c, o, u: f(c, o, u) < k,
    "<=": lambda f, k: lambda c, o, u: f(c, o, u) <= k,
    ">": lambda f, k: lambda c, o, u: f(c, o, u) > k,
    ">=": lambda f, k: lambda c, o, u: f(c, o, u) >= k,
    "==": lambda f, k: lambda c, o, u: f(c, o, u) == k,
    "!=": lambda f, k: lambda c, o, u: f(c, o, u) != k,
}
_PLAIN: Mapping[str, Callable[[Fn, Fn], Fn]] = {
    "<": lambda f, g: lambda c, o, u: f(c, o, u) < g(c, o, u),
    "<=": lambda f, g: lambda c, o, u: f(c, o, u) <= g(c, o, u),
    ">": lambda f, g: lambda c, o, u: f(c, o, u) > g(c, o, u),
    ">=": lambda f, g: lambda c, o, u: f(c, o, u) >= g(c, o, u),
    "==": lambda f, g: lambda c, o, u: f(c, o, u) == g(c, o, u),
    "!=": lambda f, g: lambda c, o, u: f(c, o, u) != g(c, o, u),
    "+": lambda f, g: lambda c, o, u: f(c, o, u) + g(c, o, u),
    "-": lambda f, g: lambda c, o, u: f(c, o, u) - g(c, o, u),
    "*": lambda f, g: lambda c, o, u: f(c, o, u) * g(c, o, u),
    "/": lambda f, g: lambda c, o, u: _div(f(c, o, u), g(c, o, u)),
}
_OPERATOR: Mapping[str, Callable[[Any, Any], Any]] = {
    "<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
    "+": operator.add, "-": operator.sub, "*": operator.mul, "/": _div,
}
_MIRROR = {"<": ">", "<=": ">=", ">": "<", ">=": "<=", "==": "==", "!=": "!="}


def _constant(t: Typed) -> tuple[bool, Any]:
    """(True, value) when ``t`` is a literal (or a negated number literal)."""
    node = t.node
    if isinstance(node, Const):
        return True, node.value
    if isinstance(node, Unary) and node.op == "-" and isinstance(node.operand, Const):
        value = node.operand.value
        if isinstance(value, float):  # otherwise the checker reported it
            return True, -value
    return False, None


# ==== compiler: typed tree -> closures ===========================================================
class _Compiler:
    """Turns a typed tree into closures ``fn(ctx, object, outer_object)``.

    While compiling it notes what the closures read beyond the view's objects,
    parameters and variables: ``reads_state`` once a closure reads the robot's
    state (a ``me.`` field, or ``distance``/``age``, which are relative to my
    pose and clock), ``pure`` while every function called is a built-in (a
    registered function may read anything, so nothing can be assumed of it).
    """

    def __init__(self) -> None:
        self.reads_state = False
        self.pure = True

    def compile(self, t: Typed) -> Fn:
        ok, value = _constant(t)
        if ok:
            return lambda c, o, u: value
        node = t.node
        match node:
            case Name() | Dotted() | ParamRef():
                assert isinstance(t.ref, Ref)
                return self.reference(t.ref)
            case Unary():
                return self.unary(t, node)
            case BoolOp():
                return self.bool_op(t, node)
            case Binary():
                return self.binary(t, node)
            case InList():
                return self.in_list(t, node)
            case Call():
                return self.call(t)
            case Quantifier():
                return self.quantifier(t, node)
        raise AssertionError(f"uncompiled node {node!r}")  # pragma: no cover

    def truth(self, t: Typed) -> Fn:
        """A closure whose result Python may test directly (bool or None)."""
        f = self.compile(t)
        if t.type == "bool":
            return f
        return lambda c, o, u: _truth(f(c, o, u))

    def number(self, t: Typed) -> Fn:
        """A closure giving a float or None (count's int becomes a float, so
        products of counts cannot grow into ints too large for a float)."""
        f = self.compile(t)
        if t.type == "any":
            return lambda c, o, u: _num(f(c, o, u))
        if isinstance(t.node, Quantifier) and t.node.kind == "count":
            return lambda c, o, u: float(f(c, o, u))
        return f

    # -- references ------------------------------------------------------------------------------
    def reference(self, ref: Ref) -> Fn:
        if ref.source == "me":
            self.reads_state = True
            return _ME_READERS[ref.name]
        norm = _NORMALIZERS[_kind_type(ref.kind)]
        name = ref.name
        if ref.source == "param":
            return lambda c, o, u: norm(c.view.param(name))
        if ref.source == "var":
            return lambda c, o, u: norm(c.view.variable(name))
        read = self.object_reader(ref, norm)
        if ref.source == "outer":
            return lambda c, o, u: read(c, u, None)
        return read

    def object_reader(self, ref: Ref, norm: Callable[[Any], Any]) -> Fn:
        if ref.kind == "field":
            if ref.name in _STATE_RELATIVE_FIELDS:
                self.reads_state = True
            return _OBJECT_FIELD_READERS[ref.name]
        name = ref.name
        if norm is _raw:
            return lambda c, o, u: o.attributes.get(name)
        return lambda c, o, u: norm(o.attributes.get(name))

    # -- operators -------------------------------------------------------------------------------
    def unary(self, t: Typed, node: Unary) -> Fn:
        (x,) = t.children
        if node.op == "not":
            f = self.truth(x)
            return lambda c, o, u: not f(c, o, u)
        g = self.number(x)
        if t.nullable:
            return lambda c, o, u: None if (v := g(c, o, u)) is None else -v
        return lambda c, o, u: -g(c, o, u)

    def bool_op(self, t: Typed, node: BoolOp) -> Fn:
        fs = tuple(self.truth(x) for x in t.children)
        if len(fs) == 2:
            f, g = fs
            if node.op == "and":
                # Operands are bools or None, so `is True` makes a strict bool.
                return lambda c, o, u: (f(c, o, u) and g(c, o, u)) is True
            return lambda c, o, u: (f(c, o, u) or g(c, o, u)) is True
        if node.op == "and":
            return lambda c, o, u: all(f(c, o, u) for f in fs)
        return lambda c, o, u: any(f(c, o, u) for f in fs)

    def binary(self, t: Typed, node: Binary) -> Fn:
        a, b = t.children
        if node.op in ("==", "!="):
            return self.equality(node.op, a, b)
        if node.op in _COMPARE_OPS:
            return self.order(node.op, a, b)
        return self.arithmetic(node.op, a, b, t.nullable)

    def equality(self, op: str, a: Typed, b: Typed) -> Fn:
        if _lenient(a.type) or _lenient(b.type):
            f, g = self.compile(a), self.compile(b)
            if op == "==":
                return lambda c, o, u: _eq(f(c, o, u), g(c, o, u))
            return lambda c, o, u: not _eq(f(c, o, u), g(c, o, u))
        # Normalised values of one family compare exactly with Python's ==,
        # None included (None == None, None != 1.0).
        return self.comparison(op, a, b)

    def order(self, op: str, a: Typed, b: Typed) -> Fn:
        if _lenient(a.type) or _lenient(b.type):
            f, g, opf = self.compile(a), self.compile(b), _OPERATOR[op]
            return lambda c, o, u: _order(opf, f(c, o, u), g(c, o, u))
        if a.nullable or b.nullable:
            f, g, opf = self.compile(a), self.compile(b), _OPERATOR[op]
            return lambda c, o, u: ((x := f(c, o, u)) is not None
                                    and (y := g(c, o, u)) is not None and opf(x, y))
        return self.comparison(op, a, b)

    def comparison(self, op: str, a: Typed, b: Typed) -> Fn:
        """Python's own comparison, with a literal side folded in."""
        left_const, lv = _constant(a)
        right_const, rv = _constant(b)
        if right_const:
            return _CONST_RIGHT[op](self.compile(a), rv)
        if left_const:
            return _CONST_RIGHT[_MIRROR[op]](self.compile(b), lv)
        return _PLAIN[op](self.compile(a), self.compile(b))

    def arithmetic(self, op: str, a: Typed, b: Typed, nullable: bool) -> Fn:
        f, g = self.number(a), self.number(b)
        if not nullable:
            return _PLAIN[op](f, g)
        opf = _OPERATOR[op]
        return lambda c, o, u: (None if (x := f(c, o, u)) is None or (y := g(c, o, u)) is None
                                else opf(x, y))

    def in_list(self, t: Typed, node: InList) -> Fn:
        x, *items = t.children
        f = self.compile(x)
        values = tuple(_constant(i)[1] for i in items)
        if _lenient(x.type):
            def hit(c: _Ctx, o: Any, u: Any) -> bool:
                v = f(c, o, u)
                return any(_eq(v, k) for k in values)
        else:
            # The checker proved every item of x's family, so hashing cannot mix
            # kinds (True and 1.0 never meet in one set).
            members = frozenset(values)

            def hit(c: _Ctx, o: Any, u: Any) -> bool:
                return f(c, o, u) in members
        if node.negated:
            return lambda c, o, u: not hit(c, o, u)
        return hit

    def call(self, t: Typed) -> Fn:
        fn = t.ref
        assert isinstance(fn, Function)
        if DEFAULT_FUNCTIONS.get(fn.name) is not fn:
            self.pure = False
        args = tuple(self.argument(fn, i, a) for i, a in enumerate(t.children))
        impl, norm = fn.fn, _NORMALIZERS[_kind_type(fn.returns)]

        def call(c: _Ctx, o: Any, u: Any) -> Any:
            values = [f(c, o, u) for f in args]
            for v in values:
                if v is None:
                    return None
            try:
                return norm(impl(*values))
            except (ArithmeticError, ValueError, TypeError):
                return None

        return call

    def argument(self, fn: Function, i: int, arg: Typed) -> Fn:
        kind = fn.params[min(i, len(fn.params) - 1)]
        if kind == "number":
            return self.number(arg)
        f = self.compile(arg)
        if arg.type == "any" and kind != "any":
            norm = _NORMALIZERS[kind]
            return lambda c, o, u: norm(f(c, o, u))
        return f

    # -- quantifiers -----------------------------------------------------------------------------
    def quantifier(self, t: Typed, node: Quantifier) -> Fn:
        tname = node.type_name
        body = self.truth(t.children[0]) if t.children else None
        if node.kind == "min_distance":
            self.reads_state = True  # distances from my pose
            return _min_distance(tname, body)
        if body is None:
            return _no_where(node.kind, tname)
        return {"any": _any, "all": _all, "count": _count}[node.kind](tname, body)


def _charge(c: _Ctx, n: int) -> None:
    if c.counter is not None:
        c.counter.objects += n


def _any(tname: str, body: Fn) -> Fn:
    def run(c: _Ctx, o: Any, u: Any) -> bool:
        n = 0
        for cand in c.view.objects(tname):
            n += 1
            if body(c, cand, o):  # the current object becomes the inner `outer`
                _charge(c, n)
                return True
        _charge(c, n)
        return False

    return run


def _all(tname: str, body: Fn) -> Fn:
    def run(c: _Ctx, o: Any, u: Any) -> bool:
        n = 0
        for cand in c.view.objects(tname):
            n += 1
            if not body(c, cand, o):
                _charge(c, n)
                return False
        _charge(c, n)
        return True

    return run


def _count(tname: str, body: Fn) -> Fn:
    def run(c: _Ctx, o: Any, u: Any) -> int:
        objs = c.view.objects(tname)
        k = 0
        for cand in objs:
            if body(c, cand, o):
                k += 1
        _charge(c, len(objs))
        return k

    return run


def _min_distance(tname: str, body: Fn | None) -> Fn:
    def run(c: _Ctx, o: Any, u: Any) -> float:
        objs = c.view.objects(tname)
        best = _INF
        for cand in objs:
            if body is None or body(c, cand, o):
                d = _distance(c, cand, None)
                if d < best:
                    best = d
        _charge(c, len(objs))
        return best

    return run


def _no_where(kind: str, tname: str) -> Fn:
    if kind == "any":
        return lambda c, o, u: len(c.view.objects(tname)) > 0
    if kind == "count":
        return lambda c, o, u: len(c.view.objects(tname))
    return lambda c, o, u: True  # `all T` with no condition holds vacuously


# ==== public objects =========================================================================
@dataclass
class WorkCounter:
    """Work charged by evaluations: ``conditions`` evaluated and candidate
    ``objects`` examined by quantifiers (see the module docstring)."""

    conditions: int = 0
    objects: int = 0


class ConditionView(Protocol):
    """What a condition reads. A view must not raise: unknown names read as None.

    ``objects(type_name)`` is the focused map's objects of that type, in a
    deterministic order (quantifiers that stop early depend on it).
    """

    @property
    def state(self) -> RobotState: ...

    def objects(self, type_name: str) -> Sequence[WorldObject]: ...

    def param(self, name: str) -> Any: ...

    def variable(self, name: str) -> Any: ...


class MapView:
    """A :class:`ConditionView` over a collection of objects (e.g. a
    :class:`~mapfocus.model.focusedmap.FocusedMap`), each type's objects sorted by id.

    >>> from mapfocus.model.space import Point
    >>> v = MapView([WorldObject("b", "item", Point(0, 0)), WorldObject("a", "item")],
    ...             RobotState("r1"), params={"radius": 0.5})
    >>> [o.id for o in v.objects("item")], v.objects("robot"), v.param("radius"), v.variable("x")
    (['a', 'b'], (), 0.5, None)
    """

    def __init__(self, objects: Iterable[WorldObject], state: RobotState,
                 params: Mapping[str, Any] = _NO_VALUES,
                 variables: Mapping[str, Any] = _NO_VALUES) -> None:
        by_type: dict[str, list[WorldObject]] = {}
        for obj in sorted(objects, key=lambda o: str(o.id)):
            by_type.setdefault(obj.type, []).append(obj)
        self._by_type = {t: tuple(objs) for t, objs in by_type.items()}
        self._state = state
        self._params, self._variables = dict(params), dict(variables)

    @property
    def state(self) -> RobotState:
        return self._state

    def objects(self, type_name: str) -> Sequence[WorldObject]:
        return self._by_type.get(type_name, ())

    def param(self, name: str) -> Any:
        return self._params.get(name)

    def variable(self, name: str) -> Any:
        return self._variables.get(name)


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

    >>> from mapfocus.model.space import Point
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
        return self._fn(_Ctx(view, counter, self.reads_state), None, None)

    def test(self, view: ConditionView, counter: WorkCounter | None = None) -> bool:
        """The expression as a strict bool: none (or a non-bool) is False."""
        return _truth(self.evaluate(view, counter))


# ==== the entry point ===========================================================================
def compile_condition(
    text: str,
    *,
    origin: Mark,
    style: str | None = None,
    types: TypeRegistry,
    functions: FunctionRegistry = DEFAULT_FUNCTIONS,
    params: Mapping[str, str] = _NO_NAMES,
    variables: Mapping[str, str] = _NO_NAMES,
    diagnostics: Diagnostics,
    key_path: str | None = None,
    expect: Expect = "bool",
    limits: ConditionLimits = DEFAULT_LIMITS,
    block_indent: int | None = None,
) -> Condition | None:
    """Check ``text`` and compile it; None after recording its diagnostics.

    ``params`` and ``variables`` map declared names to kinds (see "Static
    types"); ``expect`` is the static type the whole expression must have
    (None: any); ``style`` and ``block_indent`` place the diagnostics (see
    "Locations" in the module docstring).

    >>> from mapfocus.model.objecttypes import AttributeSpec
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
    problems, typed, checker = _analyse(text, types, functions, params, variables, expect,
                                        limits)
    for p in sorted(problems, key=lambda p: p.pos):
        mark = _mark_at(origin, style, text, p.pos, block_indent)
        diagnostics.error(mark, p.code, p.message, hint=p.hint, key_path=key_path)
    if problems or typed is None or checker is None:
        return None
    compiler = _Compiler()
    fn = compiler.compile(typed)
    return Condition(text, typed.type, frozenset(checker.types_used),
                     frozenset(checker.params_used), frozenset(checker.variables_used), typed,
                     fn, reads_state=compiler.reads_state, pure=compiler.pure)


def _analyse(text: str, types: TypeRegistry, functions: FunctionRegistry,
             params: Mapping[str, str], variables: Mapping[str, str], expect: Expect,
             limits: ConditionLimits) -> tuple[list[_Problem], Typed | None, _Checker | None]:
    """Parse and check: the problems found, and the typed tree when it parsed."""
    problems: list[_Problem] = []
    if len(text) > limits.max_length:
        problems.append(_Problem(limits.max_length, "cond-too-long",
                                 f"the condition is {len(text)} characters long; the limit is "
                                 f"{limits.max_length}", "split it, or name its parts"))
        if len(text) > 16 * limits.max_length:  # do not even tokenize megabytes
            return problems, None, None
    try:
        tree = _Parser(text, limits).parse()
    except _ParseError as exc:
        return [*problems, exc.problem], None, None
    checker = _Checker(types, functions, params, variables)
    typed = checker.check(tree, None)
    problems.extend(checker.problems)
    if expect is not None and typed.type != expect and not _lenient(typed.type):
        problems.append(_Problem(tree.start, "cond-type", _result_message(typed, expect),
                                 _result_hint(typed, expect)))
    return problems, typed, checker


def _result_message(typed: Typed, expect: str) -> str:
    return f"the condition must be {_a(expect)}, but this expression is {_a(typed.type)}"


def _result_hint(typed: Typed, expect: str) -> str | None:
    node = typed.node
    if expect == "bool" and isinstance(node, Quantifier) and node.kind == "count":
        return f"compare it, e.g. '(count {node.type_name} ...) > 0', or use 'any'"
    if expect == "bool" and typed.type == "number":
        return "compare it with something, e.g. '... < 1.0'"
    return None


def _mark_at(origin: Mark, style: str | None, text: str, offset: int,
             block_indent: int | None) -> Mark:
    """The file position of character ``offset`` of a scalar's text (see "Locations")."""
    before = text[:offset]
    newlines = before.count("\n")
    col_in_line = offset - (before.rfind("\n") + 1)
    if style in ("|", ">"):
        indent = 2 if block_indent is None else block_indent
        return Mark(origin.path, origin.line + 1 + newlines, indent + 1 + col_in_line)
    if newlines:
        return Mark(origin.path, origin.line + newlines, col_in_line + 1)
    quote = 1 if style in ("'", '"') else 0
    if quote:
        offset = _raw_offset(origin, style, offset)
    return Mark(origin.path, origin.line, origin.col + quote + offset)


_ESCAPE_LEN = {"x": 4, "u": 6, "U": 10}


def _raw_offset(origin: Mark, style: str | None, offset: int) -> int:
    """Where character ``offset`` of a quoted scalar's *value* stands in its
    source: escapes (``\\"`` ...) and doubled single quotes take more than one
    source character. Read from the file only when a diagnostic is made."""
    try:
        with open(origin.path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except (OSError, UnicodeDecodeError):
        return offset
    if not 1 <= origin.line <= len(lines):
        return offset
    raw, i = lines[origin.line - 1][origin.col:], 0  # origin.col (1-based): the opening quote
    for _ in range(offset):
        if i >= len(raw):
            return offset
        if style == '"' and raw[i] == "\\":
            i += _ESCAPE_LEN.get(raw[i + 1] if i + 1 < len(raw) else "", 2)
        elif style == "'" and raw.startswith("''", i):
            i += 2
        else:
            i += 1
    return i
