"""Run-time values of the condition language, and the operators on them.

Every compiled closure returns the run-time form of its static type, or
None: number -> float (``count`` -> int), str/id -> str, bool -> bool,
point -> a 3-tuple of floats, any -> the raw value. The normalisers here
(``as_num``, ``as_str``, ... and :data:`NORMALIZERS` by static type) give
outside data -- attributes, parameters, variables, what a function returns
-- that form, or None when it does not fit its declared kind; the
``loose_*`` operators compare values whose kind is only known at run time
(``any``) without ever raising::

    >>> as_num(3), as_num(True), as_num(10 ** 400), as_str(7)
    (3.0, None, inf, None)
    >>> loose_eq(1, 1.0), loose_eq(True, 1.0), loose_eq(None, None), divide(-1.0, 0.0)
    (True, False, True, -inf)
    >>> truth(None), truth(1), truth(True)
    (False, False, True)

See "Semantics" in :mod:`mapfocus.lang.conditions` for the rules these implement.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from mapfocus.lang.conditions.vocabulary import StaticType

__all__ = [
    "NORMALIZERS",
    "as_bool",
    "as_num",
    "as_num_nn",
    "as_point",
    "as_raw",
    "as_str",
    "as_str_nn",
    "divide",
    "loose_eq",
    "loose_order",
    "truth",
]

# The normalisers establish each static type's run-time form (module docstring),
# so that the compiled operators can use Python's own operations without guards
# wherever the static types make that safe.
_INF = math.inf
_NAN = math.nan
_NP_BOOL = np.bool_


def as_num(v: object) -> float | None:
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


def as_num_nn(v: object) -> float:
    """Like :func:`as_num`, but nan for None: for values that are never none (a timestamp)."""
    x = as_num(v)
    return _NAN if x is None else x


def as_str(v: object) -> str | None:
    """The string, else None (a str subclass as a plain copy)."""
    if type(v) is str:
        return v
    # A str subclass could override ==; a plain copy cannot.
    return str.__str__(v) if isinstance(v, str) else None


def as_str_nn(v: object) -> str:
    """Like :func:`as_str`, but ``''`` for None: for values that are never none (an id)."""
    s = as_str(v)
    return "" if s is None else s


def as_bool(v: object) -> bool | None:
    """A bool (numpy's too), else None: ``1`` is not ``true``."""
    if type(v) is bool:
        return v
    return bool(v) if isinstance(v, _NP_BOOL) else None


def as_point(v: object) -> tuple[float, float, float] | None:
    """A 3-tuple of floats for 2 or 3 numbers (z defaults to 0), else None."""
    if not isinstance(v, tuple | list) or len(v) not in (2, 3):
        return None
    xs: list[float] = []
    for c in v:
        x = as_num(c)
        if x is None:
            return None
        xs.append(x)
    return (xs[0], xs[1], xs[2] if len(xs) == 3 else 0.0)


def as_raw(v: object) -> object:
    """The value itself: static type ``any``, checked where it is used."""
    return v


NORMALIZERS: Mapping[StaticType, Callable[[Any], Any]] = {
    "number": as_num, "str": as_str, "id": as_str, "bool": as_bool, "point": as_point,
    "any": as_raw, "none": as_raw, "error": as_raw,
}


def truth(v: object) -> bool:
    """Only true is true: none, and any value of another kind, count as false."""
    return v is True or (isinstance(v, _NP_BOOL) and bool(v))


def loose_eq(a: object, b: object) -> bool:
    """``==`` on values of unknown kinds: equal only within one kind."""
    if a is None or b is None:
        return a is None and b is None
    na, nb = as_num(a), as_num(b)
    if na is not None or nb is not None:
        return na == nb
    sa, sb = as_str(a), as_str(b)
    if sa is not None or sb is not None:
        return sa == sb
    ba, bb = as_bool(a), as_bool(b)
    if ba is not None or bb is not None:
        return ba is bb
    pa, pb = as_point(a), as_point(b)
    return pa is not None and pa == pb


def loose_order(op: Callable[[Any, Any], bool], a: object, b: object) -> bool:
    """``<`` and friends on values of unknown kinds: false across kinds."""
    na, nb = as_num(a), as_num(b)
    if na is not None and nb is not None:
        return op(na, nb)
    sa, sb = as_str(a), as_str(b)
    return sa is not None and sb is not None and op(sa, sb)


def divide(a: float, b: float) -> float:
    """``a / b`` that never raises: by zero it is inf with the signs' product
    sign, and nan for ``0 / 0`` (and ``nan / 0``)."""
    try:
        return a / b
    except ZeroDivisionError:
        if a != a or a == 0:
            return _NAN
        return math.copysign(_INF, a) * math.copysign(1.0, b)


