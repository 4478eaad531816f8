"""Rule files: the YAML documents that declare types, messages and focus metrics.

A rule file (``kind: rules``) has a format ``version``, may ``import`` other
rule files (paths relative to it), and holds any of these sections::

    version: 1
    kind: rules
    imports: [common.yaml]
    types:                       # object types: new ones, or attributes added
      puck:
        placement: point         # point | everywhere | any
        attributes: {colour: str, weight: {kind: float, doc: kg}}
    messages:                    # message types and their fields
      help_call:
        fields: {item: id}
    focus: {...}                 # see mapfocus.lang.focusspec

Every problem of the file and its imports is collected and reported at once
as ``path:line:col: error[code]: message``. The six types of the paper are
built in (``mapfocus/data/builtin_types.yaml``).

>>> rules = load_rules_text('''
... version: 1
... kind: rules
... focus:
...   metrics:
...     item: {radius: 1.5}
...     communication: everywhere
... ''')
>>> rules.focus.metric_for("item")
radius(distance=1.5, dims=3)
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from mapfocus.diagnostics import Diagnostics, Mark, did_you_mean
from mapfocus.errors import ConfigError
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.metrics import MetricRegistry
from mapfocus.lang.behaviourfiles import BehaviourSet, Expander, parse_behaviour_sections
from mapfocus.lang.conditions import DEFAULT_FUNCTIONS, FunctionRegistry, compile_condition
from mapfocus.lang.focusspec import parse_focus
from mapfocus.lang.kinds import LAYERS, FileKind
from mapfocus.lang.manifests import ActionRegistry
from mapfocus.lang.plugins import Plugins, bundle
from mapfocus.lang.schema import (
    INVALID,
    List,
    Str,
    describe_node,
    validate,
)
from mapfocus.lang.selector import SelectorContext, SelectorSpec, parse_selector
from mapfocus.lang.typespec import _TYPE, builtin_types, declare_sections
from mapfocus.lang.yamlsource import MapNode, Node, ScalarNode, load_yaml
from mapfocus.model.objecttypes import TypeRegistry

__all__ = [
    "KINDS",
    "SUPPORTED_VERSIONS",
    "TOP_KEYS",
    "TYPE_SCHEMA",
    "RuleSet",
    "builtin_types",
    "check_header",
    "check_rules",
    "check_semantics",
    "compile_expression",
    "load_rules",
    "load_rules_text",
]

#: Format versions this release reads, per file kind.
SUPPORTED_VERSIONS: dict[FileKind, tuple[int, ...]] = {"rules": (1,), "behaviours": (1,)}
#: File kinds known so far (later releases add behaviours and scenarios).
KINDS = tuple(SUPPORTED_VERSIONS)

#: The shape of a ``types:`` entry (see :mod:`mapfocus.lang.typespec`).
TYPE_SCHEMA = _TYPE

_COMMON_KEYS = ("version", "kind", "imports", "types", "messages")
#: The top-level keys each file kind may hold.
TOP_KEYS: dict[str, tuple[str, ...]] = {
    "rules": (*_COMMON_KEYS, "focus", "conditions", "selector"),
    "behaviours": (*_COMMON_KEYS, *LAYERS),
}


@dataclass
class RuleSet:
    """What a rule or behaviour file (with its imports) declares."""

    path: str
    types: TypeRegistry
    focus: FocusConfig
    files: list[str] = field(default_factory=list)
    kind: str = "rules"
    behaviours: BehaviourSet = field(default_factory=BehaviourSet)
    conditions: dict[str, ScalarNode] = field(default_factory=dict)
    selector_node: Node | None = None
    selector: SelectorSpec | None = None


def check_header(root: Node, path: str, sink: Diagnostics) -> str | None:
    """Check ``version`` and ``kind`` of any mapfocus file; returns the kind."""
    if not isinstance(root, MapNode):
        sink.error(root.mark, "type", "a mapfocus file is a mapping with 'version' and 'kind'")
        return None
    kind_node, version_node = root.get("kind"), root.get("version")
    kind = getattr(kind_node, "value", None)
    if kind_node is None:
        sink.error(root.mark, "missing-key", "missing required key 'kind'",
                   hint="one of: " + ", ".join(KINDS), key_path="kind")
    elif not isinstance(kind_node, ScalarNode) or not isinstance(kind, str):
        sink.error(kind_node.mark, "type", f"expected a file kind (a string), got "
                   f"{describe_node(kind_node)}", hint="one of: " + ", ".join(KINDS),
                   key_path="kind")
        kind = None
    elif kind not in SUPPORTED_VERSIONS:
        sink.error(kind_node.mark, "unknown-kind", f"unknown file kind {kind!r}",
                   hint=did_you_mean(str(kind), KINDS) or "one of: " + ", ".join(KINDS),
                   key_path="kind")
        kind = None
    version = getattr(version_node, "value", None)
    if version_node is None:
        sink.error(root.mark, "missing-key", "missing required key 'version'",
                   hint="add 'version: 1'", key_path="version")
    elif not isinstance(version_node, ScalarNode) or type(version) is not int:
        sink.error(version_node.mark, "type",
                   f"expected the format version as an integer, got {describe_node(version_node)}",
                   hint="write 'version: 1'", key_path="version")
    elif kind is not None and version not in SUPPORTED_VERSIONS[kind]:
        known = ", ".join(map(str, SUPPORTED_VERSIONS[kind]))
        sink.error(version_node.mark, "unknown-version",
                   f"unknown {kind} format version {version!r}", hint=f"this release reads {known}",
                   key_path="version")
    return kind if isinstance(kind, str) else None


class _Loader:
    def __init__(self, plugins: Plugins, sink: Diagnostics) -> None:
        self.plugins, self.sink = plugins, sink
        # An import failed: references to what it would have declared are not
        # reported again as unknown (the import error says what is wrong).
        self.incomplete = False
        self.done: dict[str, RuleSet | None] = {}
        self.stack: list[str] = []

    def load(self, path: str, text: str | bytes | None = None) -> RuleSet | None:
        key = os.path.normpath(path)
        if key in self.done:
            return self.done[key]
        root = load_yaml(path, text=text, diagnostics=self.sink)
        if root is None:
            return None
        self.stack.append(key)
        try:
            result = self._rules(root, path)
        finally:
            self.stack.pop()
        self.done[key] = result
        return result

    def _rules(self, root: Node, path: str) -> RuleSet | None:
        before = len(self.sink.items)
        kind = check_header(root, path, self.sink)
        if kind is None:
            return None
        assert isinstance(root, MapNode)
        allowed = TOP_KEYS[kind]
        for key, _ in root.items():
            if key not in allowed:
                kn = root.key_node(key)
                hint = did_you_mean(key, allowed)
                if hint is None and any(key in keys for keys in TOP_KEYS.values()):
                    hint = f"'{key}' belongs in a file of another kind"
                self.sink.error(kn.mark if kn else root.mark, "unknown-key",
                                f"unknown key '{key}' in a {kind} file", hint=hint,
                                key_path=key)
        top = len(self.stack) == 1
        # Every file starts from the bundle's types (the six built-ins, and a
        # plugin's) and merges its own declarations in.
        rules = RuleSet(path, self.plugins.types.copy(), FocusConfig(), [path], kind)
        rules.behaviours.types = rules.types
        base: FocusConfig | None = None
        imports_node = root.get("imports")
        if imports_node is not None:
            for imported in self._imports(imports_node, path):
                base = _merge_into(rules, imported, base, self.sink)
        self._sections(root, rules.types)
        if base is not None:
            rules.focus = base
        focus_node = root.get("focus")
        if focus_node is not None:
            parsed = parse_focus(focus_node, self.sink, types=rules.types,
                                 registry=self.plugins.metrics, base=base)
            if isinstance(parsed, FocusConfig):
                rules.focus = parsed
        parse_behaviour_sections(root, path, rules.behaviours, self.sink)
        self._named_conditions(root, rules)
        if root.get("selector") is not None:
            rules.selector_node = root.get("selector")
        if top:
            check_semantics(rules, self.sink, plugins=self.plugins,
                            incomplete=self.incomplete)
        if len(self.sink.items) > before:
            return None
        return rules

    def _named_conditions(self, root: MapNode, rules: RuleSet) -> None:
        node = root.get("conditions")
        if node is None:
            return
        if not isinstance(node, MapNode):
            self.sink.error(node.mark, "type", "'conditions' maps names to expressions",
                            key_path="conditions")
            return
        for name, expr in node.items():
            if not (isinstance(expr, ScalarNode) and isinstance(expr.value, str)):
                self.sink.error(expr.mark, "type", f"condition '{name}' is an expression "
                                "(a string)", key_path=f"conditions.{name}")
            elif not name.isidentifier():
                kn = node.key_node(name)
                self.sink.error(kn.mark if kn else node.mark, "condition-name",
                                f"condition name '{name}' is not an identifier",
                                key_path=f"conditions.{name}")
            else:
                rules.conditions[name] = expr

    def _sections(self, root: MapNode, types: TypeRegistry) -> None:
        declare_sections(root, types, self.sink)

    def _imports(self, node: Node, path: str) -> Iterable[RuleSet]:
        names = validate(node, List(Str()), self.sink, "imports")
        if names is INVALID:
            return
        items = getattr(node, "items", ())
        for i, (name, item) in enumerate(zip(names, items, strict=False)):
            if name is INVALID:
                continue
            target = os.path.normpath(os.path.join(os.path.dirname(path), name))
            where = f"imports[{i}]"
            if target in self.stack:
                chain = " -> ".join([*self.stack[self.stack.index(target):], target])
                self.sink.error(item.mark, "import-cycle", f"import cycle: {chain}",
                                key_path=where)
                self.incomplete = True
                continue
            if not os.path.isfile(target):
                self.sink.error(item.mark, "import-missing", f"imported file not found: {name}",
                                key_path=where)
                self.incomplete = True
                continue
            imported = self.load(target)
            if imported is not None:
                yield imported
            else:
                self.incomplete = True


def _merge_into(rules: RuleSet, imported: RuleSet, base: FocusConfig | None,
                sink: Diagnostics) -> FocusConfig | None:
    """Fold an imported file into ``rules``; returns the merged focus settings."""
    _merge_types(rules.types, imported.types)
    for name, d in imported.behaviours.defs.items():
        other = rules.behaviours.defs.get(name)
        if other is not None and other is not d:
            sink.error(d.mark, "duplicate-behaviour",
                       f"behaviour '{name}' is also defined at {other.mark}")
        rules.behaviours.defs.setdefault(name, d)
    rules.conditions.update(imported.conditions)
    if imported.selector_node is not None:
        rules.selector_node = imported.selector_node
    rules.files.extend(f for f in imported.files if f not in rules.files)
    if imported.kind != "rules":
        return base
    return imported.focus if base is None else _merge_focus(base, imported.focus)


def check_semantics(rules: RuleSet, sink: Diagnostics, *, plugins: Plugins | None = None,
                    actions: ActionRegistry | None = None, incomplete: bool = False) -> None:
    """The checks that need the whole document: expand every behaviour (unknown
    references, parameters, cycles, arities), compile every condition against
    the declared types and the bundle's functions, and check the Selector's
    automaton. (``actions=`` is deprecated: pass ``plugins=``.)"""
    first = len(sink.items)
    _check_semantics(rules, sink, bundle(plugins, caller="check_semantics", actions=actions))
    # An LLB is expanded alone and inside every tree that uses it: report once.
    seen: set[tuple[Mark, str, str]] = set()
    kept = []
    for d in sink.items[first:]:
        key = (d.mark, d.code, d.message)
        if incomplete and d.code == "unknown-behaviour":
            continue  # a cascade of the failed import, reported already
        if key not in seen:
            seen.add(key)
            kept.append(d)
    del sink.items[first:]
    sink.items.extend(kept)


def _check_semantics(rules: RuleSet, sink: Diagnostics, plugins: Plugins) -> None:
    expander = Expander(rules.behaviours, sink, actions=plugins.actions)
    functions = plugins.conditions
    for d in rules.behaviours.defs.values():
        if d.layer == "cb":
            for role in d.roles:
                expander.role_spec(d, role)
        else:  # parameterised ones too, with placeholders for required arguments
            expander.expand(d.name, placeholders=True)
    compiled: dict[tuple[int, str], Any] = {}
    for where, node, scope in expander.conditions:
        key = (id(node), scope.behaviour.name)
        if key not in compiled:
            params = {k: p.kind for k, p in scope.behaviour.params.items()}
            compiled[key] = compile_expression(str(node.value), node, where, rules.types,
                                               sink, params=params, functions=functions)
    named = {name: compile_expression(str(n.value), n, f"conditions.{name}", rules.types, sink,
                                      functions=functions)
             for name, n in rules.conditions.items()}
    if rules.selector_node is not None:
        ctx = SelectorContext(
            behaviours={n: d.layer for n, d in rules.behaviours.defs.items()},
            roles={n: tuple(d.roles) for n, d in rules.behaviours.defs.items()
                   if d.layer == "cb"},
            named=dict(rules.conditions),
            compile=lambda text, node, where: compile_expression(
                text, node, where, rules.types, sink, functions=functions),
            failed=frozenset(n for n, c in named.items() if c is None),
            types=rules.types.object_types,
        )
        rules.selector = parse_selector(rules.selector_node, ctx, sink)


def compile_expression(text: str, node: ScalarNode, where: str, types: TypeRegistry,
                       sink: Diagnostics, *, params: Mapping[str, str] | None = None,
                       functions: FunctionRegistry = DEFAULT_FUNCTIONS) -> Any:
    """Compile a condition written at ``node`` (None after recording diagnostics).

    Diagnostics inside the text are placed from the scalar's source as the
    loader kept it (:class:`~mapfocus.lang.yamlsource.SourceSpan`: where it
    starts, its quotes and escapes, a block's indentation), never by reading
    its file again: rules from a string or a bundle get the same columns.
    """
    span = node.span  # None for a node made in code: the documented default rule
    return compile_condition(text, origin=node.mark if span is None else span.mark,
                             style=node.style, types=types, functions=functions,
                             params=dict(params or {}),
                             diagnostics=sink, key_path=where,
                             block_indent=None if span is None else span.indent,
                             source=None if span is None else span.text)


def _merge_types(into: TypeRegistry, other: TypeRegistry) -> None:
    for otype in other.object_types.values():
        into.add_object_type(otype)
    for mtype in other.message_types.values():
        into.add_message_type(mtype)


def _merge_focus(base: FocusConfig, other: FocusConfig) -> FocusConfig:
    return FocusConfig({**base.metrics, **other.metrics}, other.default, other.enabled,
                       other.strength)


def check_rules(path: str | os.PathLike[str], sink: Diagnostics, *,
                text: str | bytes | None = None, plugins: Plugins | None = None,
                registry: MetricRegistry | None = None,
                actions: ActionRegistry | None = None) -> RuleSet | None:
    """Load and check a rule or behaviour file; None (diagnostics in ``sink``) if invalid.

    ``plugins`` is what the files may name: actions, condition functions,
    locality metrics, and the object types every file starts from
    (:class:`~mapfocus.lang.plugins.Plugins`; default: the built-ins and the
    installed plugins). ``registry=`` (metrics) and ``actions=`` are
    deprecated: pass a bundle.
    """
    chosen = bundle(plugins, caller="check_rules", registry=registry, actions=actions)
    return _Loader(chosen, sink).load(os.fspath(path), text)


def load_rules(path: str | os.PathLike[str], *, plugins: Plugins | None = None,
               registry: MetricRegistry | None = None,
               actions: ActionRegistry | None = None) -> RuleSet:
    """Load a rule file, raising :class:`~mapfocus.errors.ConfigError` if invalid
    (``plugins``: as for :func:`check_rules`)."""
    sink = Diagnostics()
    chosen = bundle(plugins, caller="load_rules", registry=registry, actions=actions)
    rules = check_rules(path, sink, plugins=chosen)
    if rules is None or sink.has_errors:
        raise ConfigError(sink.sorted() or [_generic(os.fspath(path))])
    return rules


def load_rules_text(text: str, name: str = "<rules>", *, plugins: Plugins | None = None,
                    registry: MetricRegistry | None = None,
                    actions: ActionRegistry | None = None) -> RuleSet:
    """Like :func:`load_rules`, from a string (imports resolve from the cwd)."""
    sink = Diagnostics()
    chosen = bundle(plugins, caller="load_rules_text", registry=registry, actions=actions)
    rules = check_rules(name, sink, text=text, plugins=chosen)
    if rules is None or sink.has_errors:
        raise ConfigError(sink.sorted() or [_generic(name)])
    return rules


def _generic(path: str) -> Any:
    from mapfocus.diagnostics import Diagnostic

    return Diagnostic(Mark(path), "invalid", "invalid rule file")
