"""The compiler of the condition language: typed tree to closures.

:class:`Compiler` turns a tree checked by :mod:`~mapfocus.lang.conditions.checker`
into nested Python closures ``fn(ctx, object, outer_object)``
(:data:`~mapfocus.lang.conditions.evaluation.Fn`). The checker has proved
the tree well typed, so the closures are specialised as they are built
rather than dispatched on node types while they run: a comparison with a
literal folds the literal in, and static types decide where run-time guards
against none and foreign kinds are needed at all ("Speed" in
:mod:`mapfocus.lang.conditions`). No closure ever raises on a compiled
condition, whatever the data in the view::

    >>> from mapfocus.lang.conditions.checker import analyse
    >>> from mapfocus.lang.conditions.evaluation import Ctx, MapView
    >>> from mapfocus.lang.conditions.functions import DEFAULT_FUNCTIONS
    >>> from mapfocus.lang.conditions.vocabulary import DEFAULT_LIMITS
    >>> from mapfocus.model.objecttypes import ObjectType, TypeRegistry
    >>> from mapfocus.model.robotstate import RobotState
    >>> types = TypeRegistry({"item": ObjectType("item")})
    >>> _, typed, _ = analyse("count item where distance < 2", types, DEFAULT_FUNCTIONS, {}, {},
    ...                       "number", DEFAULT_LIMITS)
    >>> compiler = Compiler()
    >>> fn = compiler.compile(typed)
    >>> fn(Ctx(MapView([], RobotState("r1")), None), None, None), compiler.reads_state
    (0, True)
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping
from typing import Any

from mapfocus.lang.conditions.checker import Ref, Typed
from mapfocus.lang.conditions.evaluation import Ctx, Fn
from mapfocus.lang.conditions.functions import BUILTIN_FUNCTIONS, Function
from mapfocus.lang.conditions.syntax import (
    Binary,
    BoolOp,
    Call,
    Const,
    Dotted,
    InList,
    Name,
    ParamRef,
    Quantifier,
    Unary,
)
from mapfocus.lang.conditions.values import (
    NORMALIZERS,
    as_num,
    as_num_nn,
    as_point,
    as_raw,
    as_str,
    as_str_nn,
    divide,
    loose_eq,
    loose_order,
    truth,
)
from mapfocus.lang.conditions.vocabulary import COMPARE_OPS, SELECTIONS, kind_type, lenient
from mapfocus.model.space import EVERYWHERE

__all__ = ["Compiler"]

_INF = math.inf
_NAN = math.nan


# -- readers of the candidate object (``o``) ------------------------------------------------------
def _distance(c: Ctx, o: Any, u: Any) -> float:
    """2D distance from me, computed exactly as :func:`~mapfocus.model.space.distance2d`."""
    loc = o.location
    if loc is EVERYWHERE:
        return _INF
    try:
        dx, dy = loc.x - c.mx, loc.y - c.my
        return math.sqrt(dx * dx + dy * dy)
    except (TypeError, ValueError, OverflowError):  # coordinates that are not plain floats
        x, y = as_num(loc.x), as_num(loc.y)
        if x is None or y is None:
            return _NAN
        dx, dy = x - c.mx, y - c.my
        return math.sqrt(dx * dx + dy * dy)


def _coordinate(index: int) -> Fn:
    def read(c: Ctx, o: Any, u: Any) -> float | None:
        loc = o.location
        return None if loc is EVERYWHERE else as_num(loc[index])

    return read


#: Object fields whose value depends on my state (pose, clock), not the object alone.
_STATE_RELATIVE_FIELDS = frozenset({"distance", "age"})
_OBJECT_FIELD_READERS: Mapping[str, Fn] = {
    "id": lambda c, o, u: as_str_nn(o.id),
    "type": lambda c, o, u: as_str_nn(o.type),
    "x": _coordinate(0),
    "y": _coordinate(1),
    "z": _coordinate(2),
    "distance": _distance,
    "age": lambda c, o, u: c.time - as_num_nn(o.timestamp),
    "source": lambda c, o, u: as_str_nn(o.source),
    "everywhere": lambda c, o, u: o.location is EVERYWHERE,
    "at": lambda c, o, u: None if o.location is EVERYWHERE else as_point(o.location),
}
_ME_READERS: Mapping[str, Fn] = {
    "id": lambda c, o, u: as_str_nn(c.state.robot_id),
    "x": lambda c, o, u: c.mx,
    "y": lambda c, o, u: c.my,
    "z": lambda c, o, u: as_num_nn(c.state.pose.z),
    "heading": lambda c, o, u: as_num_nn(c.state.heading),
    "time": lambda c, o, u: c.time,
    "holding": lambda c, o, u: as_str(c.state.held_item),
    "partner": lambda c, o, u: as_str(c.state.partner),
    "behaviour": lambda c, o, u: as_str(c.state.behaviour),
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
    "/": lambda f, g: lambda c, o, u: divide(f(c, o, u), g(c, o, u)),
}
_OPERATOR: Mapping[str, Callable[[Any, Any], Any]] = {
    "<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
    "+": operator.add, "-": operator.sub, "*": operator.mul, "/": divide,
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


class Compiler:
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
        return lambda c, o, u: truth(f(c, o, u))

    def number(self, t: Typed) -> Fn:
        """A closure giving a float or None (count's int becomes a float, so
        products of counts cannot grow into ints too large for a float)."""
        f = self.compile(t)
        if t.type == "any":
            return lambda c, o, u: as_num(f(c, o, u))
        if isinstance(t.node, Quantifier) and t.node.kind == "count":
            return lambda c, o, u: float(f(c, o, u))
        return f

    # -- references ------------------------------------------------------------------------------
    def reference(self, ref: Ref) -> Fn:
        if ref.source == "me":
            self.reads_state = True
            return _ME_READERS[ref.name]
        norm = NORMALIZERS[kind_type(ref.kind)]
        name = ref.name
        if ref.source == "param":
            return lambda c, o, u: norm(c.view.param(name))
        if ref.source == "var":
            return lambda c, o, u: norm(c.view.variable(name))
        if ref.source == "msg":
            return lambda c, o, u: norm(c.view.message(name))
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
        if norm is as_raw:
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
        if node.op in COMPARE_OPS:
            return self.order(node.op, a, b)
        return self.arithmetic(node.op, a, b, t.nullable)

    def equality(self, op: str, a: Typed, b: Typed) -> Fn:
        if lenient(a.type) or lenient(b.type):
            f, g = self.compile(a), self.compile(b)
            if op == "==":
                return lambda c, o, u: loose_eq(f(c, o, u), g(c, o, u))
            return lambda c, o, u: not loose_eq(f(c, o, u), g(c, o, u))
        # Normalised values of one family compare exactly with Python's ==,
        # None included (None == None, None != 1.0).
        return self.comparison(op, a, b)

    def order(self, op: str, a: Typed, b: Typed) -> Fn:
        if lenient(a.type) or lenient(b.type):
            f, g, opf = self.compile(a), self.compile(b), _OPERATOR[op]
            return lambda c, o, u: loose_order(opf, f(c, o, u), g(c, o, u))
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
        if lenient(x.type):
            def hit(c: Ctx, o: Any, u: Any) -> bool:
                v = f(c, o, u)
                return any(loose_eq(v, k) for k in values)
        else:
            # The checker proved every item of x's family, so hashing cannot mix
            # kinds (True and 1.0 never meet in one set).
            members = frozenset(values)

            def hit(c: Ctx, o: Any, u: Any) -> bool:
                return f(c, o, u) in members
        if node.negated:
            return lambda c, o, u: not hit(c, o, u)
        return hit

    def call(self, t: Typed) -> Fn:
        fn = t.ref
        assert isinstance(fn, Function)
        if BUILTIN_FUNCTIONS.find(fn.name) is not fn:  # only the built-ins are known pure
            self.pure = False
        args = tuple(self.argument(fn, i, a) for i, a in enumerate(t.children))
        impl, norm = fn.fn, NORMALIZERS[kind_type(fn.returns)]

        def call(c: Ctx, o: Any, u: Any) -> Any:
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
            norm = NORMALIZERS[kind]
            return lambda c, o, u: norm(f(c, o, u))
        return f

    # -- quantifiers -----------------------------------------------------------------------------
    def quantifier(self, t: Typed, node: Quantifier) -> Fn:
        tname = node.type_name
        body = self.truth(t.children[0]) if node.where is not None else None
        if node.kind in SELECTIONS:
            if node.key is None:  # nearest: ranked by my distance
                self.reads_state = True
                chosen = _select(tname, body, _distance, False)
            else:
                chosen = _select(tname, body, self.number(t.children[-1]),
                                 node.kind == "argmax")
            if node.field is None:
                return lambda c, o, u: (lambda obj: None if obj is None
                                        else as_str_nn(obj.id))(chosen(c, o, u))
            assert isinstance(t.ref, Ref)
            read = self.object_reader(t.ref, NORMALIZERS[kind_type(t.ref.kind)])
            return lambda c, o, u: (lambda obj: None if obj is None
                                    else read(c, obj, o))(chosen(c, o, u))
        if node.kind == "min_distance":
            self.reads_state = True  # distances from my pose
            return _min_distance(tname, body)
        if body is None:
            return _no_where(node.kind, tname)
        return {"any": _any, "all": _all, "count": _count}[node.kind](tname, body)


def _charge(c: Ctx, n: int) -> None:
    if c.counter is not None:
        c.counter.objects += n


def _any(tname: str, body: Fn) -> Fn:
    def run(c: Ctx, o: Any, u: Any) -> bool:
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
    def run(c: Ctx, o: Any, u: Any) -> bool:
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
    def run(c: Ctx, o: Any, u: Any) -> int:
        objs = c.view.objects(tname)
        k = 0
        for cand in objs:
            if body(c, cand, o):
                k += 1
        _charge(c, len(objs))
        return k

    return run


def _min_distance(tname: str, body: Fn | None) -> Fn:
    def run(c: Ctx, o: Any, u: Any) -> float:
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


def _select(tname: str, body: Fn | None, key: Fn, largest: bool) -> Fn:
    """The matching candidate with the smallest (``largest``: the
    largest) key; none when no candidate matches or has a number for a key
    (none and nan never win). Candidates come sorted by id, and only a strictly
    better key replaces the best so far, so ties go to the smallest id."""
    def run(c: Ctx, o: Any, u: Any) -> Any:
        objs = c.view.objects(tname)
        best: Any = None
        best_k = _INF
        for cand in objs:
            if body is not None and not body(c, cand, o):
                continue
            k = key(c, cand, o)
            if k is None or k != k:
                continue
            if largest:
                k = -k
            if best is None or k < best_k:
                best, best_k = cand, k
        _charge(c, len(objs))
        return best

    return run


def _no_where(kind: str, tname: str) -> Fn:
    if kind == "any":
        return lambda c, o, u: len(c.view.objects(tname)) > 0
    if kind == "count":
        return lambda c, o, u: len(c.view.objects(tname))
    return lambda c, o, u: True  # `all T` with no condition holds vacuously

