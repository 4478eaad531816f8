"""The static checker of the condition language: syntax tree to typed tree.

:func:`analyse` is the front end of compiling: it bounds the text's length,
parses it (:mod:`~mapfocus.lang.conditions.parser`) and types it with a
:class:`Checker`, which resolves every name against the declared object
types, parameters, variables and functions, checks every operator's operand
types ("Static types" in :mod:`mapfocus.lang.conditions`) and reports every
problem with a hint where one helps. The result is a tree of :class:`Typed`
nodes that the compiler (:mod:`~mapfocus.lang.conditions.compiler`) turns
into closures without checking anything again::

    >>> from mapfocus.lang.conditions.functions import DEFAULT_FUNCTIONS
    >>> from mapfocus.lang.conditions.parser import parse
    >>> from mapfocus.model.objecttypes import AttributeSpec, ObjectType
    >>> types = TypeRegistry({"item": ObjectType("item", {"held_by": AttributeSpec("held_by",
    ...                                                                            "id")})})
    >>> checker = Checker(types, DEFAULT_FUNCTIONS, {}, {})
    >>> typed = checker.check(parse("any item where held_by == me.id"), None)
    >>> typed.type, typed.children[0].children[0].ref
    ('bool', Ref(source='object', name='held_by', kind='id'))
    >>> _ = checker.check(parse("any item where hled_by == none"), None)
    >>> [(p.code, p.hint) for p in checker.problems]
    [('cond-unknown-attribute', "did you mean 'held_by'?")]
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

from mapfocus.diagnostics import did_you_mean
from mapfocus.lang.conditions.functions import Function, FunctionRegistry
from mapfocus.lang.conditions.parser import parse_tree
from mapfocus.lang.conditions.syntax import (
    Binary,
    BoolOp,
    Call,
    Const,
    Dotted,
    Expr,
    InList,
    Name,
    ParamRef,
    Quantifier,
    Unary,
)
from mapfocus.lang.conditions.vocabulary import (
    COMPARE_OPS,
    KEYWORDS,
    LITERAL_WORDS,
    ME_FIELDS,
    OBJECT_FIELDS,
    SELECTIONS,
    ConditionLimits,
    Expect,
    FunctionKind,
    Problem,
    StaticType,
    kind_type,
    lenient,
)
from mapfocus.model.objecttypes import ObjectType, TypeRegistry

__all__ = ["Checker", "Ref", "Typed", "analyse"]

@dataclass(frozen=True, slots=True)
class Ref:
    """What a name reads: ``source`` is object, outer, me, var or param;
    ``kind`` is ``field`` for a built-in field, else the declared kind."""

    source: Literal["object", "outer", "me", "var", "param", "msg"]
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
    "id": frozenset({"str", "id"}), "bool": frozenset({"bool"}), "point": frozenset({"point"}),
    "any": frozenset({"number", "str", "id", "bool", "point"}),
}


class Checker:
    """Types a syntax tree, collecting every problem rather than stopping at one.

    A name that cannot be resolved types as ``error``, which passes every
    later check (:func:`~mapfocus.lang.conditions.vocabulary.lenient`), so a
    mistake is reported once, not again by each operator above it. Besides
    the problems, the checker records what the condition reads:
    ``types_used``, ``params_used`` and ``variables_used``.
    """

    def __init__(self, types: TypeRegistry, functions: FunctionRegistry,
                 params: Mapping[str, str], variables: Mapping[str, str],
                 message: Mapping[str, str] | None = None) -> None:
        self.types, self.functions = types, functions
        self.params, self.variables = params, variables
        #: The fields ``msg.`` may name (a protocol's transition), None elsewhere.
        self.message = message
        self.problems: list[Problem] = []
        self.types_used: set[str] = set()
        self.params_used: set[str] = set()
        self.variables_used: set[str] = set()

    def error(self, pos: int, code: str, message: str, hint: str | None = None) -> None:
        self.problems.append(Problem(pos, code, message, hint))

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
        if name.lower() in LITERAL_WORDS:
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
        return kind_type(spec.kind), True, Ref(source, name, spec.kind)

    def dotted(self, node: Dotted, scope: _Scope | None) -> Typed:
        if node.base == "me":
            return self.me_field(node)
        if node.base == "var":
            return self.variable(node)
        if node.base == "msg":
            return self.message_field(node)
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

    def message_field(self, node: Dotted) -> Typed:
        if self.message is None:
            self.error(node.start, "cond-unknown-name",
                       "'msg' names the message a protocol's transition received; there is none "
                       "here", "use 'msg.' only in a protocol's message or offer transitions")
            return Typed(node, "error", True)
        kind = self.message.get(node.name)
        if kind is None:
            self.error(node.pos, "cond-unknown-message-field",
                       f"the message has no field '{node.name}'",
                       did_you_mean(node.name, self.message)
                       or f"its fields are {', '.join(sorted(self.message))}")
            return Typed(node, "error", True)
        return Typed(node, kind_type(kind), True, ref=Ref("msg", node.name, kind))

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
        return Typed(node, kind_type(kind), True, ref=Ref("var", node.name, kind))

    def param(self, node: ParamRef) -> Typed:
        kind = self.params.get(node.name)
        if kind is None:
            hint = did_you_mean(node.name, self.params) or (
                f"declared parameters: {', '.join(sorted(self.params))}" if self.params
                else "this condition has no parameters")
            self.error(node.pos, "cond-unknown-param", f"unknown parameter '${node.name}'", hint)
            return Typed(node, "error", True)
        self.params_used.add(node.name)
        return Typed(node, kind_type(kind), True, ref=Ref("param", node.name, kind))

    # -- operators -------------------------------------------------------------------------------
    def want_bool(self, t: Typed, what: str) -> None:
        if t.type != "bool" and not lenient(t.type):
            self.error(t.node.start, "cond-type", f"{what} needs a bool, got {t.type}")

    def unary(self, node: Unary, scope: _Scope | None) -> Typed:
        x = self.check(node.operand, scope)
        if node.op == "not":
            self.want_bool(x, "'not'")
            return Typed(node, "bool", False, (x,))
        if x.type != "number" and not lenient(x.type):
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
        if node.op in COMPARE_OPS:
            self.check_order(node, a, b)
            return Typed(node, "bool", False, (a, b))
        if not all(x.type == "number" or lenient(x.type) for x in (a, b)):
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
        if lenient(a.type) or lenient(b.type):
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
        fn = self.functions.find(node.name)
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
        return Typed(node, kind_type(fn.returns), True, args, fn)

    def check_argument(self, fn: Function, i: int, kind: FunctionKind, arg: Typed) -> None:
        if lenient(arg.type) or arg.type in _ACCEPTS[kind]:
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
        inner = _Scope(node.type_name, otype, scope)
        if node.where is not None:
            body = self.check(node.where, inner)
            self.want_bool(body, "'where'")
            kids = (body,)
        if node.key is not None:  # argmin/argmax: a number per candidate
            key = self.check(node.key, inner)
            if key.type != "number" and not lenient(key.type):
                self.error(key.node.start, "cond-type",
                           f"'{node.kind}' ranks by a number, got {key.type}",
                           "e.g. 'distance', or 'dist(x, y, $home_x, $home_y)'")
            kids = (*kids, key)
        if node.kind in SELECTIONS and node.field is not None:  # a field of the chosen one
            found = self.resolve(node.field, inner, "object")
            if found is None:
                assert otype is not None
                self.error(node.field_pos, "cond-unknown-attribute",
                           f"type '{node.type_name}' has no field or attribute '{node.field}'",
                           did_you_mean(node.field, [*OBJECT_FIELDS, *otype.attributes]))
                return Typed(node, "error", True, kids)
            return Typed(node, found[0], True, kids, ref=found[2])
        if node.kind in SELECTIONS:  # the chosen object's id, none when nothing matches
            return Typed(node, "id", True, kids)
        t: StaticType = "bool" if node.kind in ("any", "all") else "number"
        return Typed(node, t, False, kids)


def _a(word: str) -> str:
    return f"{'an' if word[0] in 'aeiou' else 'a'} {word}"


def _equality_problem(a: Typed, b: Typed) -> str | None:
    """Why ``a == b`` is a mistake, or None when it is a sensible test."""
    if lenient(a.type) or lenient(b.type):
        return None
    for x, y in ((a, b), (b, a)):
        if y.type == "none":
            return None if x.nullable else f"compares {_a(x.type)} that is never none with none"
    if _FAMILY[a.type] != _FAMILY[b.type]:
        return f"compares {_a(a.type)} with {_a(b.type)}, which are never equal"
    return None


def analyse(text: str, types: TypeRegistry, functions: FunctionRegistry,
            params: Mapping[str, str], variables: Mapping[str, str], expect: Expect,
            limits: ConditionLimits, message: Mapping[str, str] | None = None
            ) -> tuple[list[Problem], Typed | None, Checker | None]:
    """Parse and check ``text``: the problems found, and the typed tree (with the
    checker that typed it) when it parsed.

    ``expect`` is the static type the whole expression must have (None: any).

    >>> from mapfocus.model.objecttypes import ObjectType
    >>> from mapfocus.lang.conditions.functions import DEFAULT_FUNCTIONS
    >>> from mapfocus.lang.conditions.vocabulary import DEFAULT_LIMITS
    >>> types = TypeRegistry({"item": ObjectType("item")})
    >>> problems, typed, checker = analyse("count item", types, DEFAULT_FUNCTIONS, {}, {},
    ...                                    "bool", DEFAULT_LIMITS)
    >>> [(p.pos, p.code) for p in problems], typed.type, checker.types_used
    ([(0, 'cond-type')], 'number', {'item'})
    >>> problems[0].hint
    "compare it, e.g. '(count item ...) > 0', or use 'any'"
    """
    problems: list[Problem] = []
    if len(text) > limits.max_length:
        problems.append(Problem(limits.max_length, "cond-too-long",
                                f"the condition is {len(text)} characters long; the limit is "
                                f"{limits.max_length}", "split it, or name its parts"))
        if len(text) > 16 * limits.max_length:  # do not even tokenize megabytes
            return problems, None, None
    tree = parse_tree(text, limits)
    if isinstance(tree, Problem):
        return [*problems, tree], None, None
    checker = Checker(types, functions, params, variables, message)
    typed = checker.check(tree, None)
    problems.extend(checker.problems)
    if expect is not None and typed.type != expect and not lenient(typed.type):
        problems.append(Problem(tree.start, "cond-type", _result_message(typed, expect),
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

