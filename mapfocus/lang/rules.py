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

import functools
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from importlib.resources import files
from typing import Any, Final

from mapfocus.diagnostics import Diagnostics, Mark, did_you_mean
from mapfocus.errors import ConfigError
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.metrics import MetricRegistry
from mapfocus.lang.behaviourfiles import BehaviourSet, Expander, parse_behaviour_sections
from mapfocus.lang.conditions import DEFAULT_FUNCTIONS, FunctionRegistry, compile_condition
from mapfocus.lang.exprparams import compile_expr
from mapfocus.lang.focusspec import parse_focus
from mapfocus.lang.kinds import LAYERS, FileKind
from mapfocus.lang.manifests import ActionRegistry
from mapfocus.lang.plugins import Plugins, bundle
from mapfocus.lang.protocolspec import check_never_sent, parse_protocols
from mapfocus.lang.protocolspec import check_semantics as check_protocol
from mapfocus.lang.protocolspec import check_structure as check_protocol_structure
from mapfocus.lang.ruleparams import RuleParam, bind_text, merge_params, parse_params
from mapfocus.lang.schema import (
    INVALID,
    List,
    Str,
    describe_node,
    validate,
)
from mapfocus.lang.selector import SelectorContext, SelectorSpec, parse_selector
from mapfocus.lang.typespec import _TYPE, builtin_types, declare_sections
from mapfocus.lang.variables import (
    VariableDecl,
    merge_variables,
    parse_variables,
    variable_kinds,
)
from mapfocus.lang.yamlsource import MapNode, Node, ScalarNode, SeqNode, load_yaml
from mapfocus.model.objecttypes import TypeRegistry

__all__ = [
    "KINDS",
    "PACKAGE_MESSAGES",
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
    "package_messages",
]

#: Format versions this release reads, per file kind.
SUPPORTED_VERSIONS: dict[FileKind, tuple[int, ...]] = {"rules": (1,), "behaviours": (1,)}
#: File kinds known so far (later releases add behaviours and scenarios).
KINDS = tuple(SUPPORTED_VERSIONS)

#: The shape of a ``types:`` entry (see :mod:`mapfocus.lang.typespec`).
TYPE_SCHEMA = _TYPE

_COMMON_KEYS = ("version", "kind", "imports", "types", "messages", "variables")
#: The top-level keys each file kind may hold.
TOP_KEYS: dict[str, tuple[str, ...]] = {
    "rules": (*_COMMON_KEYS, "focus", "conditions", "selector", "params"),
    "behaviours": (*_COMMON_KEYS, *LAYERS, "protocols"),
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
    #: Per-robot variables (``variables:``), of this file and its imports.
    variables: dict[str, VariableDecl] = field(default_factory=dict)
    # The ``focus:`` sections of the file and its imports, kept for the checks
    # that need every behaviour first (``behaviour_in`` names them).
    focus_nodes: list[Node] = field(default_factory=list)
    #: Rule parameters (``params:``, :mod:`mapfocus.lang.ruleparams`), of this
    #: file and its imports; ``param_values`` the value each was bound to.
    params: dict[str, RuleParam] = field(default_factory=dict)
    param_values: dict[str, Any] = field(default_factory=dict)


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
    def __init__(self, plugins: Plugins, sink: Diagnostics,
                 params: Mapping[str, Any] | None = None) -> None:
        self.plugins, self.sink = plugins, sink
        #: Values for the top file's rule parameters (the scenario's), by name.
        self.params = dict(params or {})
        # An import failed: references to what it would have declared are not
        # reported again as unknown (the import error says what is wrong).
        self.incomplete = False
        self.done: dict[str, RuleSet | None] = {}
        self.stack: list[str] = []

    def load(self, path: str, text: str | bytes | None = None) -> RuleSet | None:
        key = os.path.normpath(path)
        if key in self.done:
            return self.done[key]
        first = len(self.sink.items)
        root = load_yaml(path, text=text, diagnostics=self.sink, keep_whole=True)
        if root is None:
            return None
        self.stack.append(key)
        try:
            result = self._rules(root, path)
        finally:
            self.stack.pop()
        if any(d.severity == "error" for d in self.sink.items[first:]):
            # The YAML's own errors that leave the tree whole (an ambiguous
            # boolean) were reported before the file was checked: still a failure.
            result = None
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
        rules.behaviours.variables = rules.variables  # one dict: the expander reads it
        base: FocusConfig | None = None
        imports_node = root.get("imports")
        if imports_node is not None:
            for imported in self._imports(imports_node, path):
                base = _merge_into(rules, imported, base, self.sink)
        self._sections(root, rules.types)
        parse_variables(root.get("variables"), self.sink, rules.variables)
        parse_params(root.get("params"), self.sink, rules.params)
        if base is not None:
            rules.focus = base
        focus_node = root.get("focus")
        if focus_node is not None:
            rules.focus_nodes.append(focus_node)
            parsed = parse_focus(focus_node, self.sink, types=rules.types,
                                 registry=self.plugins.metrics, base=base)
            if isinstance(parsed, FocusConfig):
                rules.focus = parsed
        parse_behaviour_sections(root, path, rules.behaviours, self.sink)
        parse_protocols(root.get("protocols"), path, rules.behaviours.protocols, self.sink)
        self._named_conditions(root, rules)
        if root.get("selector") is not None:
            rules.selector_node = root.get("selector")
        if top:
            self._bind_params(rules, root)
            check_semantics(rules, self.sink, plugins=self.plugins,
                            incomplete=self.incomplete)
        # Warnings (metric-never-local) leave the file valid.
        if any(d.severity == "error" for d in self.sink.items[before:]):
            return None
        return rules

    def _bind_params(self, rules: RuleSet, root: MapNode) -> None:
        """The value of every rule parameter: its default, or the one given."""
        from mapfocus.lang.ruleparams import check_param_value

        values = {name: p.default for name, p in rules.params.items()}
        for name in sorted(self.params):
            decl = rules.params.get(name)
            if decl is None:
                self.sink.error(root.mark, "unknown-param",
                                f"a value is given for parameter '{name}', which this rule "
                                "file does not declare",
                                hint=did_you_mean(name, rules.params) or "declared: "
                                + (", ".join(sorted(rules.params)) or "none"),
                                key_path=f"params.{name}")
                continue
            try:
                values[name] = check_param_value(decl, self.params[name], f"params.{name}")
            except ValueError as exc:
                self.sink.error(decl.mark or root.mark, "param-type", str(exc),
                                key_path=f"params.{name}")
        rules.param_values = values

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
    _merge_named(rules.behaviours.defs, imported.behaviours.defs, "behaviour", "defined", sink)
    _merge_named(rules.behaviours.protocols, imported.behaviours.protocols, "protocol",
                 "declared", sink)
    rules.conditions.update(imported.conditions)
    merge_variables(rules.variables, imported.variables, sink)
    merge_params(rules.params, imported.params, sink)
    kept = {id(n) for n in rules.focus_nodes}  # by identity: a diamond import adds it once
    rules.focus_nodes.extend(n for n in imported.focus_nodes if id(n) not in kept)
    if imported.selector_node is not None:
        rules.selector_node = imported.selector_node
    rules.files.extend(f for f in imported.files if f not in rules.files)
    if imported.kind != "rules":
        return base
    return imported.focus if base is None else _merge_focus(base, imported.focus)


def _merge_named(into: dict[str, Any], other: Mapping[str, Any], what: str, verb: str,
                 sink: Diagnostics) -> None:
    """Add ``other``'s behaviours (or protocols) to ``into``; one of the same
    name that is not the same object (a diamond import shares it) is an error."""
    for name, item in other.items():
        known = into.get(name)
        if known is not None and known is not item:
            sink.error(item.mark, f"duplicate-{what}",
                       f"{what} '{name}' is also {verb} at {known.mark}")
        into.setdefault(name, item)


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
    variables = variable_kinds(rules.variables)
    protocols = rules.behaviours.protocols
    for proto in protocols.values():
        check_protocol_structure(proto, sink)
        check_protocol(proto, rules.types, variables, functions, sink)
    check_never_sent(protocols, sink, _sent_by_trees(rules))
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
                                               sink, params=params, functions=functions,
                                               variables=variables)
    seen_exprs: set[tuple[int, str | None]] = set()
    for where, value, code in expander.expressions:  # fields: and to: of send, ...
        once = (id(value.node), value.result)
        if once not in seen_exprs:  # an LLB is expanded alone and in every tree using it
            seen_exprs.add(once)
            compile_expr(value, rules.types, variables, functions=functions, diagnostics=sink,
                         key_path=where, type_code=code)
    def bound(text: str, node: ScalarNode, where: str) -> Any:
        """A rule-file condition: checked with the rule parameters' kinds,
        run with their values written in (see :mod:`mapfocus.lang.ruleparams`)."""
        return _compile_bound(text, node, where, rules, sink, functions, variables)

    named = {name: bound(str(n.value), n, f"conditions.{name}")
             for name, n in rules.conditions.items()}
    if rules.behaviours.defs:
        # A focus-only file may name behaviours other files declare: checked
        # once the behaviours are known (in the file that has them).
        for focus_node in rules.focus_nodes:
            _check_behaviour_names(focus_node, "focus", rules.behaviours.defs, sink)
        _check_behaviour_comparisons(rules, expander, functions, variables, sink)
    if rules.selector_node is not None:
        ctx = SelectorContext(
            behaviours={n: d.layer for n, d in rules.behaviours.defs.items()},
            roles={n: tuple(d.roles) for n, d in rules.behaviours.defs.items()
                   if d.layer == "cb"},
            named=dict(rules.conditions),
            compile=bound,
            failed=frozenset(n for n, c in named.items() if c is None),
            types=rules.types.object_types,
        )
        rules.selector = parse_selector(rules.selector_node, ctx, sink)


def _compile_bound(text: str, node: ScalarNode, where: str, rules: RuleSet,
                   sink: Diagnostics, functions: FunctionRegistry,
                   variables: Mapping[str, str]) -> Any:
    """:func:`compile_expression` of a rule-file condition, which may read the
    rule parameters (``$NAME``): checked as written (its mistakes located),
    then, when it reads one, compiled again with the values in place."""
    kinds = {name: p.kind for name, p in rules.params.items()}
    compiled = compile_expression(text, node, where, rules.types, sink, params=kinds,
                                  functions=functions, variables=variables)
    if compiled is None or not compiled.params_used:
        return compiled
    quiet = Diagnostics()  # the text as written compiled: with literals, it does too
    fixed = compile_expression(bind_text(text, rules.param_values), node, where, rules.types,
                               quiet, functions=functions, variables=variables)
    for d in quiet.items:  # pragma: no cover - a value the kind admits always compiles
        sink.error(node.mark, d.code, d.message, key_path=where)
    return fixed


def _sent_by_trees(rules: RuleSet) -> set[str]:
    """The message kinds the behaviours' ``send`` actions name (LLBs and inline
    actions), as written: what a protocol may wait for besides its own sends."""
    found: set[str] = set()

    def walk(node: Node | None) -> None:
        if isinstance(node, MapNode):
            action = node.get("action")
            kind = _sent_kind(action.value if isinstance(action, ScalarNode) else None,
                              node.get("with"))
            if kind is not None:
                found.add(kind)
            for _key, value in node.items():
                walk(value)
        elif isinstance(node, SeqNode):
            for item in node.items:
                walk(item)

    for d in rules.behaviours.defs.values():
        kind = _sent_kind(d.action, d.with_)
        if kind is not None:
            found.add(kind)
        walk(d.tree)
        for role in d.roles.values():
            walk(role.runs)
    return found


def _sent_kind(action: object, with_: Node | None) -> str | None:
    """The message kind a ``send`` action with arguments ``with_`` names, as written."""
    kind = with_.get("message") if action == "send" and isinstance(with_, MapNode) else None
    return kind.value if isinstance(kind, ScalarNode) and isinstance(kind.value, str) else None


def _check_behaviour_comparisons(rules: RuleSet, expander: Expander,
                                 functions: FunctionRegistry, variables: Mapping[str, str],
                                 sink: Diagnostics) -> None:
    """Report ``me.behaviour == "NAME"`` (``!=``, ``in [...]``) naming no declared
    behaviour: the comparison could never hold (or always would).

    Only the conditions whose text reads ``me.behaviour`` are looked at (a
    few, if any): each is compiled again, silently (its own errors were
    reported already; a broken one is skipped), and its typed tree walked for
    string literals compared with the field.
    """
    from mapfocus.lang.conditions.locations import mark_at

    known = rules.behaviours.defs
    found: list[tuple[ScalarNode, str, dict[str, str]]] = []
    for where, node, scope in expander.conditions:
        params = {k: p.kind for k, p in scope.behaviour.params.items()}
        found.append((node, where, params))
    found += [(n, f"conditions.{name}", {}) for name, n in rules.conditions.items()]
    if rules.selector_node is not None:
        found += [(n, where, {}) for n, where in _when_nodes(rules.selector_node, "selector")]
    seen: set[int] = set()
    for node, where, params in found:
        text = node.value
        if id(node) in seen or not isinstance(text, str) or "me.behaviour" not in text:
            continue
        seen.add(id(node))
        span = node.span
        origin = node.mark if span is None else span.mark
        condition = compile_condition(text, origin=origin, style=node.style, types=rules.types,
                                      functions=functions, params=params,
                                      variables=dict(variables), diagnostics=Diagnostics())
        if condition is None or condition.tree is None:
            continue
        for pos, name in _behaviour_literals(condition.tree):
            if name not in known:
                mark = mark_at(origin, node.style, text, pos,
                               None if span is None else span.indent,
                               None if span is None else span.text)
                sink.error(mark, "unknown-behaviour",
                           f"me.behaviour is compared with '{name}', which no behaviour file "
                           "declares", hint=did_you_mean(name, known) or
                           f"declared behaviours: {', '.join(sorted(known))}", key_path=where)


def _when_nodes(node: Node, path: str) -> Iterable[tuple[ScalarNode, str]]:
    """The ``when:`` conditions under a selector section, with their key paths."""
    if isinstance(node, SeqNode):
        for i, item in enumerate(node.items):
            yield from _when_nodes(item, f"{path}[{i}]")
    elif isinstance(node, MapNode):
        for key, value in node.items():
            if key == "when" and isinstance(value, ScalarNode):
                yield value, f"{path}.when"
            else:
                yield from _when_nodes(value, f"{path}.{key}")


def _behaviour_literals(typed: Any) -> Iterable[tuple[int, str]]:
    """(text offset, name) of each string compared with ``me.behaviour`` in a
    typed condition tree (``==``, ``!=``, ``in [...]``)."""
    from mapfocus.lang.conditions.checker import Ref
    from mapfocus.lang.conditions.syntax import Binary, Const, InList

    def is_field(t: Any) -> bool:
        return isinstance(t.ref, Ref) and t.ref.source == "me" and t.ref.name == "behaviour"

    stack = [typed]
    while stack:
        t = stack.pop()
        node = t.node
        if isinstance(node, Binary) and node.op in ("==", "!=") and len(t.children) == 2:
            for a, b in (t.children, t.children[::-1]):
                if is_field(a) and isinstance(b.node, Const) and isinstance(b.node.value, str):
                    yield b.node.pos, b.node.value
        elif isinstance(node, InList) and t.children and is_field(t.children[0]):
            yield from ((c.pos, c.value) for c in node.items if isinstance(c.value, str))
        stack.extend(t.children)


def _check_behaviour_names(node: Node, path: str, known: Mapping[str, Any],
                           sink: Diagnostics) -> None:
    """Report every name in a ``behaviour_in`` metric (anywhere under ``node``,
    combinators included) that is not a declared behaviour: the metric would
    never be true."""
    if isinstance(node, SeqNode):
        for i, item in enumerate(node.items):
            _check_behaviour_names(item, f"{path}[{i}]", known, sink)
        return
    if not isinstance(node, MapNode):
        return
    for key, value in node.items():
        where = f"{path}.{key}"
        if key != "behaviour_in":
            _check_behaviour_names(value, where, known, sink)
            continue
        names = value.get("behaviours") if isinstance(value, MapNode) else value
        if isinstance(value, MapNode):
            where = f"{where}.behaviours"
        if not isinstance(names, SeqNode):
            continue  # a malformed list was reported by the focus parser
        for i, item in enumerate(names.items):
            name = item.value if isinstance(item, ScalarNode) else None
            if isinstance(name, str) and name not in known:
                sink.error(item.mark, "unknown-behaviour",
                           f"behaviour_in names '{name}', which no behaviour file declares",
                           hint=did_you_mean(name, known) or
                           f"declared behaviours: {', '.join(sorted(known))}",
                           key_path=f"{where}[{i}]")


def compile_expression(text: str, node: ScalarNode, where: str, types: TypeRegistry,
                       sink: Diagnostics, *, params: Mapping[str, str] | None = None,
                       functions: FunctionRegistry = DEFAULT_FUNCTIONS,
                       variables: Mapping[str, str] | None = None) -> Any:
    """Compile a condition written at ``node`` (None after recording diagnostics).

    Diagnostics inside the text are placed from the scalar's source as the
    loader kept it (:class:`~mapfocus.lang.yamlsource.SourceSpan`: where it
    starts, its quotes and escapes, a block's indentation), never by reading
    its file again: rules from a string or a bundle get the same columns.
    """
    span = node.span  # None for a node made in code: the documented default rule
    return compile_condition(text, origin=node.mark if span is None else span.mark,
                             style=node.style, types=types, functions=functions,
                             params=dict(params or {}), variables=dict(variables or {}),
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
                actions: ActionRegistry | None = None,
                params: Mapping[str, Any] | None = None) -> RuleSet | None:
    """Load and check a rule or behaviour file; None (diagnostics in ``sink``) if invalid.

    ``plugins`` is what the files may name: actions, condition functions,
    locality metrics, and the object types every file starts from
    (:class:`~mapfocus.lang.plugins.Plugins`; default: the built-ins and the
    installed plugins). ``registry=`` (metrics) and ``actions=`` are
    deprecated: pass a bundle. ``params`` gives the file's rule parameters
    values (:mod:`mapfocus.lang.ruleparams`; default: their defaults).
    """
    chosen = bundle(plugins, caller="check_rules", registry=registry, actions=actions)
    return _Loader(chosen, sink, params).load(os.fspath(path), text)


def load_rules(path: str | os.PathLike[str], *, plugins: Plugins | None = None,
               registry: MetricRegistry | None = None,
               actions: ActionRegistry | None = None,
               params: Mapping[str, Any] | None = None) -> RuleSet:
    """Load a rule file, raising :class:`~mapfocus.errors.ConfigError` if invalid
    (``plugins`` and ``params``: as for :func:`check_rules`)."""
    sink = Diagnostics()
    chosen = bundle(plugins, caller="load_rules", registry=registry, actions=actions)
    rules = check_rules(path, sink, plugins=chosen, params=params)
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


#: The package's copy of ``rules/messages.yaml``, relative to ``mapfocus``.
PACKAGE_MESSAGES: Final = "data/messages.yaml"


@functools.cache
def package_messages() -> TypeRegistry:
    """The types the package's copy of ``rules/messages.yaml`` declares (the
    shipped handshake's messages), read once; only the built-in types and
    primitives are in scope, so installed plugins cannot change them.

    >>> sorted(package_messages().message_types)[:3]
    ['answer_no', 'answer_yes', 'confirm']
    """
    sink = Diagnostics()
    text = files("mapfocus").joinpath(PACKAGE_MESSAGES).read_text("utf-8")
    rules = check_rules(f"<mapfocus/{PACKAGE_MESSAGES}>", sink, text=text,
                        plugins=Plugins.builtin())
    if rules is None or sink.has_errors:
        raise ConfigError(sink.sorted())
    return rules.types
