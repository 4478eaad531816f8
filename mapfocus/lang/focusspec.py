"""The ``focus:`` section of a rule file: locality metrics per object type.

::

    focus:
      enabled: true          # false: IsLocal always true (the paper's control)
      strength: 1.0          # in [0, 1]; see mapfocus.focus.config
      default: everywhere    # metric for types not listed below
      metrics:
        item: {radius: 1.5}                       # scalar: the first parameter
        robot: {radius: {distance: 2.0, dims: 2}} # mapping: named parameters
        communication: everywhere                 # a name alone: no parameters
        intention:
          any:                                    # combinators take metric lists
            - addressed_to_me
            - concerns_within: {radius: 2.0}
            - concerns_partner

A metric is written as its registered name, or as a one-key mapping from the
name to its parameters. Everything is checked against the
:class:`~mapfocus.focus.metrics.MetricRegistry` and the declared object types
before any metric is built; every problem is reported with its position.

Error codes: ``unknown-metric``, ``metric-form``, ``unknown-param``,
``missing-param``, ``param-type``, ``param-range``, ``unknown-type``,
``unknown-attribute`` (plus the schema codes of :mod:`mapfocus.lang.schema`).

Warning ``metric-never-local``: a geometric metric (:data:`GEOMETRIC_METRICS`,
which measure where the object itself is) on a type whose objects are
located EveryWhere (``placement: everywhere``, e.g. ``communication``). No
point is near EveryWhere, so such a metric is never true and the objects
never reach the focused map; what is meant is usually "a message from
someone near me", which is ``concerns_within: {radius: R, attribute: sender}``
(the distance to the sender's ``robot`` object):

>>> from mapfocus.lang.yamlsource import load_yaml
>>> from mapfocus.model.objecttypes import ObjectType
>>> types = TypeRegistry({"communication": ObjectType("communication",
...                                                   placement="everywhere")})
>>> sink = Diagnostics()
>>> node = load_yaml("r.yaml", text="metrics: {communication: {radius: 3}}", diagnostics=sink)
>>> isinstance(parse_focus(node, sink, types=types), FocusConfig)  # a warning, not an error
True
>>> print(sink.items[0].format())  # doctest: +NORMALIZE_WHITESPACE
r.yaml:1:27: warning[metric-never-local]: metric 'radius' measures where a
    'communication' object is, but communication objects are located EveryWhere:
    it is never true (at focus.metrics.communication.radius); to keep messages
    from robots near me, write 'concerns_within: {radius: 3, attribute: sender}'
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from mapfocus.diagnostics import Diagnostics, did_you_mean
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.metrics import DEFAULT_REGISTRY, Metric, MetricRegistry, Param
from mapfocus.lang.schema import (
    INVALID,
    AnySchema,
    Bool,
    Field,
    Float,
    Invalid,
    Map,
    MapOf,
    OneOf,
    Str,
    validate,
)
from mapfocus.lang.yamlsource import MapNode, Node, ScalarNode, SeqNode
from mapfocus.model.objecttypes import ObjectType, TypeRegistry

__all__ = [
    "FOCUS",
    "FOCUS_JSON_SCHEMA",
    "FOCUS_KEYS",
    "GEOMETRIC_METRICS",
    "METRIC_JSON_SCHEMA",
    "METRIC_SPEC",
    "parse_focus",
    "parse_metric",
]

#: A metric spec: a registered name, or {name: parameters} (the parameters
#: are checked against the metric's manifest by the parser, not here).
METRIC_SPEC = OneOf(Str(), MapOf(AnySchema(), min_len=1, max_len=1),
                    doc="a registered metric name, or a mapping of one name to its parameters")
#: The ``focus:`` section: the one declaration the parser's keys and the JSON
#: Schema both come from.
FOCUS = Map(
    {
        "enabled": Field(Bool(), default=True, doc="false: IsLocal always true (focus off)"),
        "strength": Field(Float(min=0.0, max=1.0), default=1.0, doc="focus strength in [0, 1]"),
        "default": Field(METRIC_SPEC),
        "metrics": Field(MapOf(METRIC_SPEC), doc="object type -> metric"),
    },
    name="focus section",
)
FOCUS_KEYS = tuple(FOCUS.fields)
_SETTINGS = Map({k: FOCUS.fields[k] for k in ("enabled", "strength")}, name="focus settings")
METRIC_JSON_SCHEMA: dict[str, Any] = METRIC_SPEC.to_json_schema()
FOCUS_JSON_SCHEMA: dict[str, Any] = FOCUS.to_json_schema()


#: The built-in metrics that measure where the object itself is: never true
#: for an object located EveryWhere (``metric-never-local``).
GEOMETRIC_METRICS: frozenset[str] = frozenset({"radius", "fov"})


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


class _MetricCompiler:
    """Checks and builds metric specs for one object type."""

    def __init__(self, registry: MetricRegistry, otype: ObjectType | None,
                 sink: Diagnostics) -> None:
        self.registry, self.otype, self.sink = registry, otype, sink

    def metric(self, node: Node, path: str) -> Metric | Invalid:
        if isinstance(node, ScalarNode) and isinstance(node.value, str):
            return self._build(node.value, node, None, path)
        if isinstance(node, MapNode) and len(node) == 1:
            (name, args), = node.items()
            key = node.key_node(name)
            return self._build(name, key if key is not None else node, args, _join(path, name))
        self.sink.error(node.mark, "metric-form",
                        "a metric is a name, or a mapping of one name to its parameters",
                        key_path=path)
        return INVALID

    def _build(self, name: str, at: Node, args: Node | None, path: str) -> Metric | Invalid:
        spec = self.registry.spec(name)
        if spec is None:
            hint = did_you_mean(name, self.registry.names())
            self.sink.error(at.mark, "unknown-metric", f"unknown metric '{name}'", hint=hint,
                            key_path=path)
            return INVALID
        params = self._params(name, spec, at, args, path)
        if params is INVALID:
            return INVALID
        if name in GEOMETRIC_METRICS and self.otype is not None and (
                self.otype.placement == "everywhere"):
            self._never_local(name, at, params, path)
        return self.registry.build(name, params)

    def _never_local(self, name: str, at: Node, params: Mapping[str, Any], path: str) -> None:
        """Warn of the EveryWhere trap: a geometric metric on objects located EveryWhere."""
        t = self.otype.name if self.otype is not None else "?"
        reach = params.get("distance", params.get("range"))
        radius = f"{reach:g}" if isinstance(reach, int | float) else "R"
        self.sink.warning(
            at.mark, "metric-never-local",
            f"metric '{name}' measures where a '{t}' object is, but {t} objects are located "
            "EveryWhere: it is never true", key_path=path,
            hint="to keep messages from robots near me, write "
                 f"'concerns_within: {{radius: {radius}, attribute: sender}}'")

    def _params(self, name: str, spec: Mapping[str, Param], at: Node, args: Node | None,
                path: str) -> dict[str, Any] | Invalid:
        shorthand = False
        if args is None or (isinstance(args, ScalarNode) and args.value is None):
            given: dict[str, Node] = {}
        elif isinstance(args, MapNode) and not _takes_metrics(spec):
            given = dict(args.items())
        elif spec:
            given = {next(iter(spec)): args}  # shorthand for the first parameter
            shorthand = True
        else:
            self.sink.error(args.mark, "unknown-param", f"metric '{name}' takes no parameters",
                            key_path=path)
            return INVALID
        out: dict[str, Any] = {}
        ok = True
        suggested: set[str] = set()
        for key, value in given.items():
            param = spec.get(key)
            if param is None:
                holder = args.key_node(key) if isinstance(args, MapNode) else None
                hint = did_you_mean(key, spec)
                if hint:
                    suggested.add(hint.split("'")[1])
                self.sink.error((holder or value).mark, "unknown-param",
                                f"metric '{name}' has no parameter '{key}'",
                                hint=hint, key_path=_join(path, key))
                ok = False
                continue
            # The key path names only what the user wrote, not an implied parameter.
            converted = self._value(param, value, path if shorthand else _join(path, key))
            ok = ok and converted is not INVALID
            out[key] = converted
        for key, param in spec.items():
            # A misspelt parameter was reported with its did-you-mean already.
            if param.required and key not in given and key not in suggested:
                self.sink.error(at.mark, "missing-param",
                                f"metric '{name}' needs parameter '{key}' ({param.kind})",
                                key_path=_join(path, key))
                ok = False
            elif key not in given and param.kind in ("attribute", "attributes"):
                ok = self._default_attributes(name, key, param, at, path) and ok
        return out if ok else INVALID

    def _default_attributes(self, name: str, key: str, param: Param, at: Node,
                            path: str) -> bool:
        """A defaulted attribute parameter must exist on the type, as a written one must."""
        if self.otype is None:
            return True
        names = [param.default] if param.kind == "attribute" else list(param.default)
        missing = [a for a in names if a not in self.otype.attributes]
        if missing:
            self.sink.error(at.mark, "unknown-attribute",
                            f"metric '{name}' reads attribute '{missing[0]}' (its default "
                            f"'{key}'), which type '{self.otype.name}' does not declare",
                            hint=f"declare it under types.{self.otype.name}.attributes, or "
                                 f"set '{key}'", key_path=path)
        return not missing

    def _value(self, param: Param, node: Node, path: str) -> Any:
        kind = param.kind
        if kind == "metric":
            return self.metric(node, path)
        if kind in ("metrics", "strs", "attributes"):
            if not isinstance(node, SeqNode) or not node.items:
                self.sink.error(node.mark, "param-type", f"expected a non-empty list ({kind})",
                                key_path=path)
                return INVALID
            item_kind = {"metrics": "metric", "strs": "str", "attributes": "attribute"}[kind]
            items = [self._value(Param(item_kind), n, f"{path}[{i}]")  # type: ignore[arg-type]
                     for i, n in enumerate(node.items)]
            return INVALID if any(v is INVALID for v in items) else items
        if not isinstance(node, ScalarNode):
            self.sink.error(node.mark, "param-type", f"expected {kind}, got a collection",
                            key_path=path)
            return INVALID
        return self._scalar(param, node, path)

    def _scalar(self, param: Param, node: ScalarNode, path: str) -> Any:
        v, kind = node.value, param.kind
        if kind in ("float", "int"):
            if not isinstance(v, int | float) or isinstance(v, bool) or (
                kind == "int" and not isinstance(v, int)
            ):
                self.sink.error(node.mark, "param-type", f"expected {kind}, got {v!r}",
                                key_path=path)
                return INVALID
            # .inf is no distance, time or angle: a metric with it would be
            # "always local" spelled so that every distance bound overflows.
            if not math.isfinite(v) or (param.min is not None and v < param.min) or (
                param.max is not None and v > param.max
            ):
                finite = "" if math.isfinite(v) else "a finite "
                self.sink.error(node.mark, "param-range",
                                f"expected {finite}{kind} {_range_text(param)}, got {v!r}",
                                key_path=path)
                return INVALID
            return float(v) if kind == "float" else v
        if kind == "bool":
            if not isinstance(v, bool):
                self.sink.error(node.mark, "param-type", f"expected bool, got {v!r}",
                                key_path=path)
                return INVALID
            return v
        if not isinstance(v, str):
            self.sink.error(node.mark, "param-type", f"expected {kind}, got {v!r}", key_path=path)
            return INVALID
        if kind == "attribute" and self.otype is not None and v not in self.otype.attributes:
            self.sink.error(node.mark, "unknown-attribute",
                            f"type '{self.otype.name}' has no attribute '{v}'",
                            hint=did_you_mean(v, self.otype.attributes), key_path=path)
            return INVALID
        return v


def _range_text(param: Param) -> str:
    if param.min is not None and param.max is not None:
        return f"in [{param.min:g}, {param.max:g}]"
    if param.min is not None:
        return f">= {param.min:g}"
    if param.max is not None:
        return f"<= {param.max:g}"
    return "that is a number"


def _takes_metrics(spec: Mapping[str, Param]) -> bool:
    return len(spec) == 1 and next(iter(spec.values())).kind in ("metric", "metrics")


def parse_metric(node: Node, sink: Diagnostics, *, key_path: str = "",
                 registry: MetricRegistry = DEFAULT_REGISTRY,
                 otype: ObjectType | None = None) -> Metric | Invalid:
    """Check one metric spec and build it (INVALID after recording diagnostics)."""
    return _MetricCompiler(registry, otype, sink).metric(node, key_path)


def parse_focus(node: Node, sink: Diagnostics, *, types: TypeRegistry,
                registry: MetricRegistry = DEFAULT_REGISTRY, key_path: str = "focus",
                base: FocusConfig | None = None) -> FocusConfig | Invalid:
    """Check a ``focus:`` section and build its :class:`FocusConfig`.

    ``base`` holds metrics from imported files; this section overrides them.
    """
    if not isinstance(node, MapNode):
        sink.error(node.mark, "type", "expected a mapping with 'metrics'", key_path=key_path)
        return INVALID
    before = len(sink.items)
    settings_node = MapNode(node.mark, tuple(
        (k, v) for k, v in node.entries if k.value in ("enabled", "strength")))
    settings = validate(settings_node, _SETTINGS, sink, key_path)
    allowed = tuple(FOCUS.fields)  # what the declaration says now (JSON Schema alike)
    for key, _ in node.items():
        if key not in allowed:
            kn = node.key_node(key)
            sink.error(kn.mark if kn else node.mark, "unknown-key", f"unknown key '{key}'",
                       hint=did_you_mean(key, allowed), key_path=_join(key_path, key))
    metrics: dict[str, Metric] = dict(base.metrics) if base else {}
    default = base.default if base else None
    default_node = node.get("default")
    if default_node is not None:
        built = parse_metric(default_node, sink, key_path=_join(key_path, "default"),
                             registry=registry)
        default = built if isinstance(built, Metric) else default
    metrics_node = node.get("metrics")
    if isinstance(metrics_node, MapNode):
        _parse_metric_map(metrics_node, sink, types, registry, _join(key_path, "metrics"),
                          metrics)
    elif metrics_node is not None:
        sink.error(metrics_node.mark, "type", "expected a mapping of object type to metric",
                   key_path=_join(key_path, "metrics"))
    # Warnings (metric-never-local) do not make the section invalid.
    if any(d.severity == "error" for d in sink.items[before:]) or settings is INVALID:
        return INVALID
    # Settings the section leaves out are inherited from the imported files.
    enabled = settings["enabled"] if "enabled" in node or base is None else base.enabled
    strength = settings["strength"] if "strength" in node or base is None else base.strength
    kwargs: dict[str, Any] = {"metrics": metrics, "enabled": enabled, "strength": strength}
    if default is not None:
        kwargs["default"] = default
    return FocusConfig(**kwargs)


def _parse_metric_map(node: MapNode, sink: Diagnostics, types: TypeRegistry,
                      registry: MetricRegistry, path: str, out: dict[str, Metric]) -> None:
    for type_name, spec in node.items():
        otype = types.object_types.get(type_name)
        type_path = _join(path, type_name)
        if otype is None:
            kn = node.key_node(type_name)
            sink.error(kn.mark if kn else node.mark, "unknown-type",
                       f"unknown object type '{type_name}'",
                       hint=did_you_mean(type_name, types.object_types), key_path=type_path)
            continue
        built = parse_metric(spec, sink, key_path=type_path, registry=registry, otype=otype)
        if isinstance(built, Metric):
            out[type_name] = built
