"""Locality metrics: the ``IsLocal(obj, CurrentState)`` of Algorithm 1.

A metric decides, for one object type, whether an object is local to the
robot in its current state. The metric need not be geometric (section 3.2):
messages located EVERYWHERE are local by the ``everywhere`` metric, another
robot's intention by whether it is addressed to me or concerns my partner.

Every metric answers two ways that must agree exactly:

* :meth:`Metric.local` -- one object, plain Python (the reference semantics);
* :meth:`Metric.mask` -- a :class:`Batch` of objects of one type at once, with
  numpy, which is what the Map Focuser runs.

and it states a :meth:`Metric.bound`: a radius outside which it is never
true (None when it has none), which lets the incremental focuser look only
at objects near the robot.

Metrics are primitives in a :class:`MetricRegistry`, with typed parameters
(:class:`Param`), so that YAML documents can be checked against the registry
before anything is built. Users register their own::

    >>> from mapfocus.model.space import Point
    >>> from mapfocus.model.worldobject import WorldObject
    >>> from mapfocus.model.robotstate import RobotState
    >>> registry = MetricRegistry.with_builtins()
    >>> @registry.function("heavy", params={"min_kg": Param("float", min=0)})
    ... def heavy(obj, state, ctx, *, min_kg):
    ...     return obj.attributes.get("kg", 0) >= min_kg
    >>> m = registry.build("heavy", {"min_kg": 5.0})
    >>> m.local(WorldObject("i", "item", Point(0, 0), {"kg": 7}), RobotState("r1"), NO_CONTEXT)
    True

Focus strength ``s`` in (0, 1] relaxes metrics by one rule (:meth:`Metric.scaled`):
every radius, range and TTL ``b`` becomes ``b / s`` and a field-of-view
half-angle ``h`` becomes ``pi - s * (pi - h)``; metrics that are not about
distance, angle or age (everywhere, addressed-to-me, partner, held item,
behaviour) are untouched. ``s = 1`` is the metric as declared; ``s = 0`` is
focus off, handled by :class:`~mapfocus.focus.config.FocusConfig` (IsLocal always
true). Under ``all``/``any`` the local set only grows as ``s`` falls; ``not``
inverts that, as it must.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, Protocol

import numpy as np
import numpy.typing as npt

from mapfocus._compat import deprecated_names
from mapfocus.errors import RegistryError
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import angle_diff, bearing, within
from mapfocus.model.worldmodel import Batch
from mapfocus.model.worldobject import WorldObject
from mapfocus.registry import Registry

__all__ = [
    "BUILTIN_METRICS",
    "DEFAULT_REGISTRY",
    "NO_CONTEXT",
    "AddressedToMe",
    "All",
    "Always",
    "AnyOf",
    "BehaviourIn",
    "BoolArray",
    "ConcernsPartner",
    "ConcernsWithin",
    "EverywhereMetric",
    "FieldOfView",
    "FloatArray",
    "FocusContext",
    "FunctionMetric",
    "HeldItem",
    "LocalFn",
    "Metric",
    "MetricFactory",
    "MetricPrimitive",
    "MetricRegistry",
    "Not",
    "Param",
    "ParamKind",
    "Radius",
    "Ttl",
    "grid_bound",
    "register_metric",
]

BoolArray = npt.NDArray[np.bool_]
FloatArray = npt.NDArray[np.float64]
ParamKind = Literal[
    "float", "int", "bool", "str", "strs", "attribute", "attributes", "metric", "metrics",
    "type", "message", "expr", "fields", "recipient", "variable",
]

_TWO_PI = 2.0 * math.pi
_REQUIRED: Any = object()


class FocusContext(Protocol):
    """What a metric may look up beyond the object itself."""

    def lookup(self, object_id: str) -> WorldObject | None:
        """The object with ``object_id`` in the (serial copy of the) world model."""
        ...


class _NoContext:
    def lookup(self, object_id: str) -> WorldObject | None:
        return None


#: A context that knows no objects (for metrics that never look anything up).
NO_CONTEXT: FocusContext = _NoContext()


@dataclass(frozen=True)
class Param:
    """A typed metric (or action) parameter. ``kind`` ``attribute`` names an
    attribute of the object type the metric is declared for (checked by
    validation).

    Three kinds serve actions whose values are computed when they run, from
    the robot's focused map (see :mod:`mapfocus.lang.expressions`):

    * ``expr`` -- an expression of the condition language whose value must
      be of the attribute kind ``result`` (``id``, ``point``, ``float``, ...;
      None: any);
    * ``fields`` -- a mapping field -> expression, checked against the
      ``messages:`` declaration of the kind the action's ``message``
      parameter names;
    * ``recipient`` -- ``"*"`` (everyone), ``partner``, or an expression of
      kind ``id`` (``me.partner``, ``var.x``, ``"r2"``).

    and one names something the rules declare: ``variable``, a variable of
    the ``variables:`` section (``set``'s ``var``, see
    :mod:`mapfocus.lang.variables`).

    >>> Param("expr", result="point").required
    True
    """

    kind: ParamKind
    default: Any = _REQUIRED
    min: float | None = None
    max: float | None = None
    doc: str = ""
    result: str | None = None

    @property
    def required(self) -> bool:
        return self.default is _REQUIRED


class Metric(ABC):
    """Base class of locality metrics. Subclasses set ``name`` and ``params``."""

    name: ClassVar[str] = ""
    params: ClassVar[Mapping[str, Param]] = {}
    doc: ClassVar[str] = ""

    @abstractmethod
    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        """IsLocal for one object."""

    def mask(self, batch: Batch, state: RobotState, ctx: FocusContext) -> BoolArray:
        """IsLocal for every object of ``batch``; default: :meth:`local` per object."""
        objs = batch.objects
        return np.fromiter(
            (o is not None and self.local(o, state, ctx) for o in objs), np.bool_, len(objs)
        )

    def bound(self) -> float | None:
        """A distance beyond which this metric is never true, or None."""
        return None

    def scaled(self, strength: float) -> Metric:
        """This metric at focus strength ``strength`` in (0, 1]."""
        return self

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in vars(self).items())
        return f"{self.name}({args})"


def grid_bound(metric: Metric) -> float | None:
    """The distance bound a focuser may search the grid within, or None (look
    at every object): a bound that is not finite bounds nothing. An infinite
    one (``Radius(math.inf)``, or a radius relaxed by a focus strength so
    small that ``b / s`` overflows) would make the grid's cell arithmetic
    overflow; a NaN one would compare false with every distance.

    >>> grid_bound(Radius(2.0)), grid_bound(Radius(math.inf)), grid_bound(Ttl(3.0))
    (2.0, None, None)
    """
    bound = metric.bound()
    return bound if bound is not None and math.isfinite(bound) else None


def _relax(value: float, strength: float) -> float:
    return value / strength


# -- geometric ------------------------------------------------------------
class Radius(Metric):
    """Local when within ``distance`` metres of the robot (``dims`` 2 or 3)."""

    name = "radius"
    params = {
        "distance": Param("float", min=0.0, doc="radius in metres"),
        "dims": Param("int", 3, min=2, max=3, doc="2: ignore z; 3: euclidean in R^3"),
    }

    def __init__(self, distance: float, dims: int = 3) -> None:
        self.distance, self.dims = float(distance), int(dims)

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        return within(obj.location, state.pose, self.distance, dims=self.dims)

    def mask(self, batch: Batch, state: RobotState, ctx: FocusContext) -> BoolArray:
        p = state.pose
        d2 = batch.x - p.x
        d2 *= d2
        dy = batch.y - p.y
        dy *= dy
        d2 += dy
        if self.dims == 3:
            dz = batch.z - p.z
            dz *= dz
            d2 += dz
        return d2 <= self.distance * self.distance

    def bound(self) -> float:
        return self.distance

    def scaled(self, strength: float) -> Metric:
        return Radius(_relax(self.distance, strength), self.dims)


class FieldOfView(Metric):
    """Local when within ``range`` (2D) and ``angle`` degrees centred on the heading."""

    name = "fov"
    params = {
        "angle": Param("float", min=0.0, max=360.0, doc="full opening angle in degrees"),
        "range": Param("float", min=0.0, doc="distance in metres (in the x-y plane)"),
    }

    def __init__(self, angle: float, range: float, *, half_angle: float | None = None) -> None:
        self.angle, self.range = float(angle), float(range)
        self.half_angle = math.radians(self.angle) / 2.0 if half_angle is None else half_angle

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        if not within(obj.location, state.pose, self.range, dims=2):
            return False
        b = bearing(state.pose, obj.location)
        return angle_diff(b, state.heading) <= self.half_angle

    def mask(self, batch: Batch, state: RobotState, ctx: FocusContext) -> BoolArray:
        p = state.pose
        dx = batch.x - p.x
        dy = batch.y - p.y
        near = dx * dx + dy * dy <= self.range * self.range
        d = np.fmod(np.abs(np.arctan2(dy, dx) - state.heading), _TWO_PI)
        d = np.where(d > math.pi, _TWO_PI - d, d)
        return near & (d <= self.half_angle)

    def bound(self) -> float:
        return self.range

    def scaled(self, strength: float) -> Metric:
        half = math.pi - strength * (math.pi - self.half_angle)
        return FieldOfView(math.degrees(2 * half), _relax(self.range, strength), half_angle=half)


# -- non-geometric ----------------------------------------------------------
class EverywhereMetric(Metric):
    """Always local: Communication@EveryWhere (section 4.1)."""

    name = "everywhere"

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        return True

    def mask(self, batch: Batch, state: RobotState, ctx: FocusContext) -> BoolArray:
        return np.ones(batch.n, dtype=np.bool_)


class Ttl(Metric):
    """Local while the object is at most ``seconds`` old (stale objects drop out)."""

    name = "ttl"
    params = {"seconds": Param("float", min=0.0, doc="maximum age in seconds")}

    def __init__(self, seconds: float) -> None:
        self.seconds = float(seconds)

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        return state.time - obj.timestamp <= self.seconds

    def mask(self, batch: Batch, state: RobotState, ctx: FocusContext) -> BoolArray:
        return state.time - batch.timestamp <= self.seconds

    def scaled(self, strength: float) -> Metric:
        return Ttl(_relax(self.seconds, strength))


_BROADCAST = (None, "*", "all")


class AddressedToMe(Metric):
    """Local when the object's ``attribute`` names me (or, with ``broadcast``,
    nobody in particular: unset, ``*`` or ``all``)."""

    name = "addressed_to_me"
    params = {
        "attribute": Param("attribute", "addressee", doc="attribute holding the addressee"),
        "broadcast": Param("bool", True, doc="a message to everyone is addressed to me too"),
    }

    def __init__(self, attribute: str = "addressee", broadcast: bool = True) -> None:
        self.attribute, self.broadcast = attribute, bool(broadcast)

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        to = obj.attributes.get(self.attribute)
        return to == state.robot_id or (self.broadcast and to in _BROADCAST)


class ConcernsWithin(Metric):
    """Local when the object or robot named by ``attribute`` is within
    ``radius`` of me (an intention about something nearby). Naming me counts
    as distance 0; an unknown or EVERYWHERE target is not local."""

    name = "concerns_within"
    params = {
        "radius": Param("float", min=0.0, doc="metres from the robot to the concerned object"),
        "attribute": Param("attribute", "concerns", doc="attribute holding the object id"),
        "dims": Param("int", 2, min=2, max=3),
    }

    def __init__(self, radius: float, attribute: str = "concerns", dims: int = 2) -> None:
        self.radius, self.attribute, self.dims = float(radius), attribute, int(dims)

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        target = obj.attributes.get(self.attribute)
        if not isinstance(target, str):
            return False
        if target == state.robot_id:
            return True
        other = ctx.lookup(target)
        return other is not None and within(other.location, state.pose, self.radius,
                                            dims=self.dims)

    def scaled(self, strength: float) -> Metric:
        return ConcernsWithin(_relax(self.radius, strength), self.attribute, self.dims)


class ConcernsPartner(Metric):
    """Local when one of ``attributes`` names my current partner."""

    name = "concerns_partner"
    params = {
        "attributes": Param("attributes", ("sender", "concerns"),
                            doc="attributes compared with the partner's id"),
    }

    def __init__(self, attributes: Sequence[str] = ("sender", "concerns")) -> None:
        self.attributes = tuple(attributes)

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        partner = state.partner
        return partner is not None and any(
            obj.attributes.get(a) == partner for a in self.attributes
        )


class HeldItem(Metric):
    """Local when the object is the item I hold."""

    name = "held_item"

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        return state.held_item is not None and obj.id == state.held_item


class BehaviourIn(Metric):
    """Local while my current behaviour is one of ``behaviours``."""

    name = "behaviour_in"
    params = {"behaviours": Param("strs", doc="behaviour names")}

    def __init__(self, behaviours: Sequence[str]) -> None:
        self.behaviours = frozenset(behaviours)

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        return state.behaviour in self.behaviours

    def mask(self, batch: Batch, state: RobotState, ctx: FocusContext) -> BoolArray:
        return np.full(batch.n, state.behaviour in self.behaviours, dtype=np.bool_)


# -- combinators -------------------------------------------------------------
class All(Metric):
    """Local when every child metric says so (bound: the smallest child bound)."""

    name = "all"
    params = {"metrics": Param("metrics")}

    def __init__(self, metrics: Sequence[Metric]) -> None:
        self.metrics = tuple(metrics)

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        return all(m.local(obj, state, ctx) for m in self.metrics)

    def mask(self, batch: Batch, state: RobotState, ctx: FocusContext) -> BoolArray:
        out = np.ones(batch.n, dtype=np.bool_)
        for m in self.metrics:
            out &= m.mask(batch, state, ctx)
        return out

    def bound(self) -> float | None:
        bounds = [b for b in (m.bound() for m in self.metrics) if b is not None]
        return min(bounds) if bounds else None

    def scaled(self, strength: float) -> Metric:
        return All([m.scaled(strength) for m in self.metrics])


class AnyOf(Metric):
    """Local when some child metric says so (bound only if every child has one)."""

    name = "any"
    params = {"metrics": Param("metrics")}

    def __init__(self, metrics: Sequence[Metric]) -> None:
        self.metrics = tuple(metrics)

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        return any(m.local(obj, state, ctx) for m in self.metrics)

    def mask(self, batch: Batch, state: RobotState, ctx: FocusContext) -> BoolArray:
        out = np.zeros(batch.n, dtype=np.bool_)
        for m in self.metrics:
            out |= m.mask(batch, state, ctx)
        return out

    def bound(self) -> float | None:
        bounds = [m.bound() for m in self.metrics]
        if not bounds or any(b is None for b in bounds):
            return None
        return max(b for b in bounds if b is not None)

    def scaled(self, strength: float) -> Metric:
        return AnyOf([m.scaled(strength) for m in self.metrics])


class Not(Metric):
    """Local when the child metric is not (never bounded)."""

    name = "not"
    params = {"metric": Param("metric")}

    def __init__(self, metric: Metric) -> None:
        self.metric = metric

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        return not self.metric.local(obj, state, ctx)

    def mask(self, batch: Batch, state: RobotState, ctx: FocusContext) -> BoolArray:
        return ~self.metric.mask(batch, state, ctx)

    def scaled(self, strength: float) -> Metric:
        return Not(self.metric.scaled(strength))


class Always(Metric):
    """IsLocal always true: the paper's focus-off control condition."""

    name = "always"

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        return True

    def mask(self, batch: Batch, state: RobotState, ctx: FocusContext) -> BoolArray:
        return np.ones(batch.n, dtype=np.bool_)


# -- user metrics from plain functions -----------------------------------------
LocalFn = Callable[..., bool]


class FunctionMetric(Metric):
    """A metric made from a function ``fn(obj, state, ctx, **params) -> bool``."""

    def __init__(self, fn: LocalFn, bound: float | None, params: Mapping[str, Any],
                 name: str = "") -> None:
        self._fn, self._bound, self._params = fn, bound, dict(params)
        self.metric_name = name or getattr(fn, "__name__", "metric")

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._params.items())
        return f"{self.metric_name}({args})"

    def local(self, obj: WorldObject, state: RobotState, ctx: FocusContext) -> bool:
        return bool(self._fn(obj, state, ctx, **self._params))

    def bound(self) -> float | None:
        return self._bound


MetricFactory = type[Metric] | Callable[..., Metric]


@dataclass(frozen=True)
class MetricPrimitive:
    """One registered metric: what builds it, its typed parameters, its documentation."""

    name: str
    factory: MetricFactory
    params: Mapping[str, Param] = field(default_factory=dict)
    doc: str = ""


class MetricRegistry(Registry[MetricPrimitive]):
    """Named metric primitives with typed parameters (BehaviorTree.CPP style).

    A :class:`~mapfocus.registry.Registry` of :class:`MetricPrimitive`, filled
    from the ``mapfocus.metrics`` entry-point group. YAML documents may only
    name registered metrics; :meth:`build` creates one from already-validated
    parameters. A registry holds only what was registered into it:
    ``MetricRegistry()`` is empty, :meth:`with_builtins` holds the built-ins.
    """

    kind = "metric"
    plugin_kind = "metrics"

    @classmethod
    def with_builtins(cls) -> MetricRegistry:
        """A registry of the built-in metrics only (no installed plugins)."""
        reg = cls()
        for m in BUILTIN_METRICS:
            reg.register(m)
        return reg

    def register(self, metric: type[Metric]) -> type[Metric]:
        """Register a :class:`Metric` subclass under its ``name``; usable as a decorator."""
        self.add(metric.name, MetricPrimitive(metric.name, metric, metric.params,
                                              (metric.__doc__ or "").strip()))
        return metric

    def function(
        self,
        name: str,
        *,
        params: Mapping[str, Param] | None = None,
        bound: str | float | None = None,
    ) -> Callable[[LocalFn], LocalFn]:
        """Decorator registering ``fn(obj, state, ctx, **params) -> bool`` as ``name``.

        ``bound`` is a distance, or the name of a parameter holding one, when
        the metric is never true farther than that from the robot.
        """

        def deco(fn: LocalFn) -> LocalFn:
            def factory(**kwargs: Any) -> Metric:
                b = kwargs[bound] if isinstance(bound, str) else bound
                return FunctionMetric(fn, b, kwargs, name)

            self.add(name, MetricPrimitive(name, factory, dict(params or {}),
                                           (fn.__doc__ or "").strip()))
            return fn

        return deco

    def spec(self, name: str) -> Mapping[str, Param] | None:
        """The typed parameters of metric ``name``, or None if there is no such metric."""
        m = self.find(name)
        return None if m is None else m.params

    def doc(self, name: str) -> str:
        return self.get(name).doc

    @property
    def docs(self) -> dict[str, str]:
        """Every metric's documentation, by name (a snapshot)."""
        return {n: m.doc for n, m in self.items()}

    def build(self, name: str, params: Mapping[str, Any]) -> Metric:
        """Instantiate metric ``name`` with ``params`` (defaults filled in)."""
        m = self.find(name)
        if m is None:
            raise RegistryError(f"unknown metric '{name}'")
        kwargs = {k: p.default for k, p in m.params.items() if not p.required}
        kwargs.update(params)
        missing = [k for k, p in m.params.items() if p.required and k not in kwargs]
        if missing:
            raise RegistryError(f"metric '{name}' needs {', '.join(missing)}")
        return m.factory(**kwargs)


BUILTIN_METRICS: tuple[type[Metric], ...] = (
    Radius, FieldOfView, EverywhereMetric, Ttl, AddressedToMe, ConcernsWithin, ConcernsPartner,
    HeldItem, BehaviourIn, All, AnyOf, Not, Always,
)

#: The metrics of the default bundle (:meth:`mapfocus.lang.plugins.Plugins.default`):
#: the built-ins and, loaded on first use, the installed plugins';
#: :func:`register_metric` adds to it.
DEFAULT_REGISTRY = MetricRegistry.with_builtins().defer_plugins()


def register_metric(
    name: str, *, params: Mapping[str, Param] | None = None, bound: str | float | None = None
) -> Callable[[LocalFn], LocalFn]:
    """Register a function metric in :data:`DEFAULT_REGISTRY`.

    See :meth:`MetricRegistry.function`.
    """
    return DEFAULT_REGISTRY.function(name, params=params, bound=bound)


# 0.1 called the ``everywhere`` metric ``Everywhere_``, a near-twin of the GS symbol.
__getattr__ = deprecated_names(__name__, {"Everywhere_": "EverywhereMetric"}, globals())
