"""Behaviour files: LLBs, HLBs and CBs in YAML (section 3.4 of the paper).

::

    version: 1
    kind: behaviours
    imports: [../rules/types.yaml]      # rule files (types, messages) or behaviour files
    llb:                                 # low level: one registered action, bound
      GoToItem:
        doc: move toward the nearest recognised item
        params: {speed: {kind: float, default: 0.4}}
        action: move_to_nearest
        with: {type: item, speed: $speed, tolerance: 0.25}
    hlb:                                 # high level: a tree of LLBs, HLBs, conditions
      GET-ITEM:
        tree:
          sequence:
            memory: true
            children:
              - selector:
                  memory: false
                  children:
                    - condition: "any item where distance < 0.3"
                    - GoToItem: {speed: 0.5}
              - CatchItem
    cb:                                  # cooperative: roles, protocol, abort, completion
      BRING-ITEM-TO-HOME:
        roles:
          leader: {runs: LeadHome}
          supporter: {runs: SupportMate}
        protocol:                        # how they agree (see mapfocus.lang.protocolspec)
          use: recruit                   # declared under protocols: (behaviours/recruit.yaml)
          roles: {leader: caller, supporter: volunteer}
          with: {call_timeout: 10, confirm_timeout: 5}
        abort: {timeout: 120}
        complete: "me.holding == none"

Tree nodes: a behaviour name (``CatchItem``), a reference with arguments
(``{GoToItem: {speed: 0.5}}``), a condition (``{condition: EXPR}``), an
inline action (``{action: wait, with: {seconds: 1}}``), a composite
(``sequence``, ``selector`` or ``fallback``, ``parallel``) with
``children``, or a decorator (``inverter``, ``retry: {attempts, child}``,
``repeat: {times, child}``, ``timeout: {seconds, child}``, ``one_shot``,
``failure_is_success``, ... see :data:`mapfocus.lang.treespec.DECORATORS`).
Sequences and selectors must say ``memory: true|false``: py_trees needs it
and the two differ in behaviour, so it is never guessed.

Parameters (``params``) make behaviours reusable: ``$name`` in ``with``
values and references is replaced by the argument, and conditions read it
as ``$name``. Everything is checked against the registries, the declared
types and messages, and the other behaviours before any tree is built;
references are expanded into a :mod:`mapfocus.lang.treespec` tree, and cycles in
composition are errors.

The shape of each section is declared once, as :mod:`mapfocus.lang.schema`
objects (:data:`DEFINITIONS`, :data:`TREE_NODE` and the maps they hold): the
parser takes the keys it accepts from them, and
:mod:`mapfocus.lang.jsonschemas` renders them as the JSON Schema of behaviour
files.

>>> sorted(DEFINITIONS["cb"].fields)
['abort', 'complete', 'doc', 'params', 'protocol', 'roles']
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Final, get_args

from mapfocus.diagnostics import Diagnostics, Mark, did_you_mean
from mapfocus.focus.metrics import Param, ParamKind
from mapfocus.lang import treespec as spec
from mapfocus.lang.exprparams import ExprValue, expr_text
from mapfocus.lang.kinds import LAYERS, Layer
from mapfocus.lang.manifests import DEFAULT_ACTIONS, ActionRegistry
from mapfocus.lang.protocolspec import ProtocolDef
from mapfocus.lang.schema import (
    INVALID,
    Bool,
    Custom,
    Field,
    Float,
    Int,
    List,
    Map,
    MapOf,
    Null,
    OneOf,
    Ref,
    Schema,
    Str,
    check_keys,
)
from mapfocus.lang.schema import Any as AnyValue
from mapfocus.lang.variables import VariableDecl
from mapfocus.lang.yamlsource import MapNode, Node, ScalarNode, SeqNode
from mapfocus.model.objecttypes import TypeRegistry

__all__ = [
    "ABORT",
    "CB_PROTOCOL",
    "COMPOSITE_ALIASES",
    "COMPOSITE_BODIES",
    "CONDITION_NODE",
    "DECORATOR_BODIES",
    "DEFINITIONS",
    "INLINE_ACTION",
    "LAYERS",
    "NODE",
    "PARAM_DECL",
    "PARAM_KINDS",
    "RECIPIENT_WORDS",
    "ROLE",
    "TREE_KEYWORDS",
    "TREE_NODE",
    "BehaviourDef",
    "BehaviourSet",
    "Expander",
    "Layer",
    "ParamDecl",
    "Placeholder",
    "RoleDef",
    "parse_behaviour_sections",
]

_REQUIRED: Any = object()

# -- the grammar, declared once ------------------------------------------------------------
# The parser below reads these sections by hand (a tree's meaning depends on
# the behaviours, parameters and actions around it), but every key it accepts
# comes from these declarations, which mapfocus.lang.jsonschemas renders as
# the JSON Schema of behaviour files: add a key here and both know it.

#: The kinds a behaviour parameter can have (a subset of the metrics' kinds).
PARAM_KINDS: Final[tuple[ParamKind, ...]] = ("float", "int", "bool", "str", "type", "message")
#: Composite keywords and the py_trees composite each builds.
COMPOSITE_ALIASES: Final[Mapping[str, spec.CompositeKind]] = {
    "sequence": "sequence", "selector": "selector", "fallback": "selector",
    "parallel": "parallel"}
#: Words of the tree language: a behaviour cannot be named after one.
TREE_KEYWORDS: Final = (*COMPOSITE_ALIASES, "condition", "action", *spec.DECORATORS)

#: A tree node, wherever one is written (``tree``, ``children``, ``child``, ``runs``).
NODE: Ref[Any] = Ref("node", lambda: TREE_NODE)
_POSITIVE = Float(gt=0)
_POLICIES: Final[tuple[spec.ParallelPolicy, ...]] = get_args(spec.ParallelPolicy)
_LABEL = Field(Str(), doc="the node's name in traces and pictures")
_CHILDREN = Field(List(NODE, min_len=1), required=True)

CONDITION_NODE = Map({"condition": Field(Str(), required=True, doc="an expression")},
                     name="condition")
INLINE_ACTION = Map({
    "action": Field(Str(), required=True, doc="a registered action"),
    "with": Field(MapOf(AnyValue), doc="the action's arguments"),
    "name": _LABEL,
}, name="inline action")
#: The body of each composite kind (``fallback`` is a ``selector``).
COMPOSITE_BODIES: Final[Mapping[spec.CompositeKind, Map]] = {
    **dict.fromkeys(("sequence", "selector"), Map({
        "children": _CHILDREN,
        "memory": Field(Bool(), required=True,
                        doc="true: a RUNNING child is resumed; false: start again each tick"),
        "name": _LABEL,
    }, name="sequence or selector")),
    "parallel": Map({
        "children": _CHILDREN,
        "policy": Field(Str(enum=_POLICIES), default="success_on_all"),
        "synchronise": Field(Bool(), default=True),
        "name": _LABEL,
    }, name="parallel"),
}
#: The value of each decorator's parameter: retry and repeat count (whole numbers).
_DECORATOR_PARAM: Mapping[str, Schema[Any]] = {
    "retry": Int(min=1), "repeat": Int(min=1), "timeout": _POSITIVE}
#: The body of each decorator: a node, or ``{PARAM: value, child: node}``.
DECORATOR_BODIES: Final[Mapping[spec.DecoratorKind, Schema[Any]]] = {
    kind: NODE if kind not in spec.DECORATOR_PARAMS else Map({
        spec.DECORATOR_PARAMS[kind]: Field(_DECORATOR_PARAM[kind], required=True),
        "child": Field(NODE, required=True),
    }, name=kind)
    for kind in spec.DECORATORS
}
_PARAM_BODIES: Final = {kind: body for kind, body in DECORATOR_BODIES.items()
                        if isinstance(body, Map)}


def _check_reference(node: Node, sink: Diagnostics, key_path: str) -> Any:
    """``{Name: {arg: value}}`` (or ``{Name: null}``): a behaviour called with arguments."""
    value = _REFERENCE_ARGS.check(node, sink, key_path)
    if value is INVALID or (len(value) == 1 and not set(value) & set(TREE_KEYWORDS)):
        return value
    sink.error(node.mark, "tree-node", "a behaviour called with arguments is a mapping of "
               "one behaviour name to its arguments", key_path=key_path or None)
    return INVALID


_REFERENCE_ARGS = MapOf(OneOf(MapOf(AnyValue), Null))
_REFERENCE = Custom(_check_reference, name="behaviour with arguments", json={
    "type": "object", "minProperties": 1, "maxProperties": 1,
    "propertyNames": {"not": {"enum": list(TREE_KEYWORDS)}},
    "additionalProperties": {"type": ["object", "null"]},
    "description": "a behaviour called with arguments"})

#: What a tree node can be, in the order the parser tries them.
TREE_NODE: Final[OneOf] = OneOf(
    Str(),
    CONDITION_NODE,
    INLINE_ACTION,
    *(Map({key: Field(COMPOSITE_BODIES[kind], required=True)})
      for key, kind in COMPOSITE_ALIASES.items()),
    *(Map({kind: Field(body, required=True)}) for kind, body in DECORATOR_BODIES.items()),
    _REFERENCE,
    doc="a behaviour name, a reference with arguments, a condition, an action, "
        "a composite or a decorator",
)

# The keys of tree-node mappings whose values hold nodes (children, child), and
# those whose values never do (memory, with, ...): where references are looked for.
_NODE_KEYS: Final = frozenset(
    key for body in (*COMPOSITE_BODIES.values(), *DECORATOR_BODIES.values())
    if isinstance(body, Map) for key, f in body.fields.items()
    if f.schema is NODE or (isinstance(f.schema, List) and f.schema.item is NODE))
_VALUE_KEYS: Final = frozenset(
    key for body in (CONDITION_NODE, INLINE_ACTION, *COMPOSITE_BODIES.values(),
                     *DECORATOR_BODIES.values())
    if isinstance(body, Map) for key in body.fields) - _NODE_KEYS

_PARAM_KIND = Str(enum=PARAM_KINDS)
PARAM_DECL = Map({
    "kind": Field(_PARAM_KIND, required=True),
    "default": Field(AnyValue, doc="the value when a call gives none"),
    "doc": Field(Str()),
}, name="parameter")
_PARAMS = Field(MapOf(OneOf(_PARAM_KIND, PARAM_DECL)),
                doc="parameters, read as $name in 'with', arguments and conditions")
_DOC = Field(Str(), doc="what the behaviour does")

ROLE = Map({
    "runs": Field(NODE, required=True, doc="the behaviour a robot in this role runs"),
    "doc": Field(Str()),
    "complete": Field(Str(), doc="condition: the CB is done for this role"),
}, name="role")
CB_PROTOCOL = Map({
    "use": Field(Str(), required=True, doc="a protocol declared under protocols:"),
    "roles": Field(MapOf(Str()), required=True,
                   doc="CB role -> the protocol role its robots drive"),
    "with": Field(MapOf(Float(min=0)), default={}, doc="the protocol's parameters (s)"),
}, name="protocol use")
#: A CB is run by several robots: two roles at least.
_ROLES = MapOf(ROLE, min_len=2)
ABORT = Map({
    "timeout": Field(_POSITIVE, doc="seconds before the CB gives up (impatience)"),
}, name="abort")
#: The body of an LLB, an HLB and a CB.
DEFINITIONS: Final[Mapping[Layer, Map]] = {
    "llb": Map({"doc": _DOC, "params": _PARAMS, "action": INLINE_ACTION.fields["action"],
                "with": INLINE_ACTION.fields["with"]}, name="LLB"),
    "hlb": Map({"doc": _DOC, "params": _PARAMS, "tree": Field(NODE, required=True)},
               name="HLB"),
    "cb": Map({
        "doc": _DOC, "params": _PARAMS,
        "roles": Field(_ROLES, required=True, doc="role name -> what it runs"),
        "protocol": Field(CB_PROTOCOL, required=True,
                          doc="how the robots agree: a protocol and its roles"),
        "abort": Field(ABORT),
        "complete": Field(Str(), doc="condition: the CB is done"),
    }, name="CB"),
}


@dataclass(frozen=True)
class Placeholder:
    """Stands for an argument of kind ``kind`` while a definition is checked alone."""

    kind: str


@dataclass(frozen=True)
class ParamDecl:
    """A declared behaviour parameter."""

    name: str
    kind: str
    default: Any = _REQUIRED
    mark: Mark | None = None

    @property
    def required(self) -> bool:
        return self.default is _REQUIRED


@dataclass
class RoleDef:
    name: str
    runs: Node | None
    mark: Mark
    complete: ScalarNode | None = None


@dataclass
class BehaviourDef:
    """One LLB, HLB or CB as written, before expansion."""

    name: str
    layer: Layer
    path: str
    mark: Mark
    doc: str = ""
    params: dict[str, ParamDecl] = field(default_factory=dict)
    action: str | None = None            # llb
    action_mark: Mark | None = None
    with_: MapNode | None = None         # llb
    tree: Node | None = None             # hlb
    roles: dict[str, RoleDef] = field(default_factory=dict)   # cb
    protocol: dict[str, Any] = field(default_factory=dict)   # cb: use, roles, with
    protocol_node: MapNode | None = None                     # cb
    abort: dict[str, float] = field(default_factory=dict)     # cb
    complete: ScalarNode | None = None   # cb
    misspelt: bool = False  # had unknown keys: what they meant may be missing

    def uses(self) -> list[str]:
        """Names of the behaviours this one refers to (for graphs and cycles)."""
        out: list[str] = []
        if self.tree is not None:
            _collect_refs(self.tree, out)
        for role in self.roles.values():
            if role.runs is not None:
                _collect_refs(role.runs, out)
        return out


def _collect_refs(node: Node, out: list[str]) -> None:
    if isinstance(node, ScalarNode) and isinstance(node.value, str):
        if node.value not in out:
            out.append(node.value)
    elif isinstance(node, MapNode):
        for key, value in node.items():
            if key in _VALUE_KEYS:
                continue
            if key in COMPOSITE_ALIASES or key in spec.DECORATORS or key in _NODE_KEYS:
                _collect_refs(value, out)
            elif key not in out:
                out.append(key)
    elif isinstance(node, SeqNode):
        for item in node.items:
            _collect_refs(item, out)


@dataclass
class BehaviourSet:
    """All behaviours known to a robot's rules, with what they can refer to."""

    defs: dict[str, BehaviourDef] = field(default_factory=dict)
    types: TypeRegistry = field(default_factory=TypeRegistry)
    files: list[str] = field(default_factory=list)
    #: Per-robot variables the trees may read and set (:mod:`mapfocus.lang.variables`).
    variables: dict[str, VariableDecl] = field(default_factory=dict)
    #: The protocols CBs agree by (:mod:`mapfocus.lang.protocolspec`), by name.
    protocols: dict[str, ProtocolDef] = field(default_factory=dict)

    def layer_of(self, name: str) -> Layer | None:
        d = self.defs.get(name)
        return None if d is None else d.layer


# -- parsing one file's sections --------------------------------------------------------
def parse_behaviour_sections(root: MapNode, path: str, into: BehaviourSet,
                             sink: Diagnostics) -> None:
    """Read the ``llb``, ``hlb`` and ``cb`` sections of ``root`` into ``into``."""
    for layer in LAYERS:
        section = root.get(layer)
        if section is None:
            continue
        if not isinstance(section, MapNode):
            sink.error(section.mark, "type", f"'{layer}' is a mapping of behaviour names",
                       key_path=layer)
            continue
        for name, body in section.items():
            key = section.key_node(name)
            mark = key.mark if key else section.mark
            where = f"{layer}.{name}"
            if name in into.defs:
                other = into.defs[name]
                sink.error(mark, "duplicate-behaviour",
                           f"behaviour '{name}' is already defined at {other.mark}",
                           key_path=where)
                continue
            if name in TREE_KEYWORDS:
                sink.error(mark, "reserved-name", f"'{name}' is a keyword of the tree language",
                           key_path=where)
                continue
            parsed = _parse_def(name, layer, body, path, mark, where, sink)
            if parsed is not None:
                into.defs[name] = parsed


def _parse_def(name: str, layer: Layer, body: Node, path: str, mark: Mark, where: str,
               sink: Diagnostics) -> BehaviourDef | None:
    if not isinstance(body, MapNode):
        sink.error(body.mark, "type", f"{layer.upper()} '{name}' is a mapping", key_path=where)
        return None
    # A CB's old recruit: gets an error of its own (cb-recruit-replaced), not a
    # second one as an unknown key.
    keys = body if layer != "cb" else MapNode(body.mark, tuple(
        e for e in body.entries if e[0].value != "recruit"))
    misspelt = check_keys(keys, DEFINITIONS[layer], sink, where)
    d = BehaviourDef(name, layer, path, mark, misspelt=misspelt)
    doc = body.get("doc")
    if isinstance(doc, ScalarNode) and isinstance(doc.value, str):
        d.doc = doc.value
    params = body.get("params")
    if params is not None:
        d.params = _parse_params(params, f"{where}.params", sink)
    if layer == "llb":
        _parse_llb(d, body, where, sink)
    elif layer == "hlb":
        d.tree = body.get("tree")
        if d.tree is None and not misspelt:  # else the misspelt key was the tree
            sink.error(body.mark, "missing-key", f"HLB '{name}' needs a 'tree'",
                       key_path=f"{where}.tree")
    else:
        _parse_cb(d, body, where, sink)
    return d


def _parse_llb(d: BehaviourDef, body: MapNode, where: str, sink: Diagnostics) -> None:
    action = body.get("action")
    if action is None and d.misspelt:
        pass  # the misspelt key was probably 'action': reported already
    elif not (isinstance(action, ScalarNode) and isinstance(action.value, str)):
        sink.error(_at(action, body), "missing-key" if action is None else "type",
                   f"LLB '{d.name}' needs 'action: <primitive name>'",
                   key_path=f"{where}.action")
    else:
        d.action, d.action_mark = action.value, action.mark
    with_ = body.get("with")
    if with_ is not None and not isinstance(with_, MapNode):
        sink.error(with_.mark, "type", "'with' is a mapping of parameters",
                   key_path=f"{where}.with")
    elif isinstance(with_, MapNode):
        d.with_ = with_


def _parse_cb(d: BehaviourDef, body: MapNode, where: str, sink: Diagnostics) -> None:
    roles = body.get("roles")
    if not isinstance(roles, MapNode) or len(roles) < _ROLES.min_len:
        sink.error(_at(roles, body), "cb-roles",
                   f"CB '{d.name}' needs 'roles' with two or more roles (e.g. leader, "
                   "supporter): a cooperative behaviour is run by several robots",
                   key_path=f"{where}.roles")
    else:
        for role, spec_node in roles.items():
            role_key = roles.key_node(role)
            rmark = role_key.mark if role_key else roles.mark
            runs = spec_node.get("runs") if isinstance(spec_node, MapNode) else None
            done = spec_node.get("complete") if isinstance(spec_node, MapNode) else None
            if isinstance(spec_node, MapNode):
                check_keys(spec_node, ROLE, sink, f"{where}.roles.{role}")
            if runs is None:
                sink.error(rmark, "cb-role-without-behaviour",
                           f"role '{role}' of CB '{d.name}' runs no behaviour",
                           hint="add 'runs: <behaviour name>'", key_path=f"{where}.roles.{role}")
            role_done = done if isinstance(done, ScalarNode) and isinstance(done.value, str) \
                else None
            if done is not None and role_done is None:
                sink.error(done.mark, "type", "'complete' is a condition (a string)",
                           key_path=f"{where}.roles.{role}.complete")
            d.roles[role] = RoleDef(role, runs, rmark, role_done)
    recruit = _gone(body, "recruit", "cb-recruit-replaced",
                    "'recruit:' is gone: a CB names the protocol its robots agree by",
                    "write 'protocol: {use: recruit, roles: {leader: caller, supporter: "
                    "volunteer}, with: {...}}' and import behaviours/recruit.yaml (or a "
                    "protocol of your own)", where, sink)
    proto = body.get("protocol")
    if isinstance(proto, MapNode):
        _parse_protocol_use(d, proto, f"{where}.protocol", sink)
    elif recruit is None:
        sink.error(_at(proto, body), "missing-key" if proto is None else "type",
                   f"CB '{d.name}' needs 'protocol: {{use: NAME, roles: {{CB role: protocol "
                   "role}}' (how its robots agree)", key_path=f"{where}.protocol")
    abort = body.get("abort")
    if isinstance(abort, MapNode):
        _gone(abort, "mate_lost", "cb-abort-mate-lost",
              "a lost mate is the protocol's business now: its 'silence:' transition",
              "give the time to the protocol: 'protocol: {with: {mate_lost: SECONDS}}'",
              f"{where}.abort", sink)
        # mate_lost has an error of its own (above); every other key is checked.
        check_keys(MapNode(abort.mark, tuple(e for e in abort.entries
                                             if e[0].value != "mate_lost")),
                   ABORT, sink, f"{where}.abort")
        for key, value in abort.items():
            if key in ABORT.fields:
                num = _number(value, f"{where}.abort.{key}", sink, positive=True)
                if num is not None:
                    d.abort[key] = num
    elif abort is not None:
        sink.error(abort.mark, "type", "'abort' is a mapping", key_path=f"{where}.abort")
    complete = body.get("complete")
    if isinstance(complete, ScalarNode) and isinstance(complete.value, str):
        d.complete = complete
    elif complete is not None:
        sink.error(complete.mark, "type", "'complete' is a condition (a string)",
                   key_path=f"{where}.complete")


def _gone(body: MapNode, key: str, code: str, message: str, hint: str, where: str,
          sink: Diagnostics) -> Node | None:
    """Report ``key`` of ``body`` (a key of an older format, with what replaced
    it) at the key itself; its value, or None when it is absent."""
    value = body.get(key)
    if value is not None:
        kn = body.key_node(key)
        sink.error(kn.mark if kn else value.mark, code, message, hint=hint,
                   key_path=f"{where}.{key}")
    return value


def _parse_protocol_use(d: BehaviourDef, node: MapNode, where: str, sink: Diagnostics) -> None:
    """``protocol: {use, roles, with}``: its shape now, the names once every
    protocol is known (:meth:`Expander._check_protocol`)."""
    checked = CB_PROTOCOL.check(node, sink, where)
    if not isinstance(checked, dict):
        return
    d.protocol = {k: v for k, v in checked.items() if v is not INVALID}
    d.protocol_node = node
    roles = d.protocol.get("roles")
    if isinstance(roles, dict) and d.roles:
        rnode = node.get("roles")
        meant: set[str] = set()  # the roles a misspelt one stands for
        for role in roles:
            if role not in d.roles:
                kn = rnode.key_node(role) if isinstance(rnode, MapNode) else None
                guess = did_you_mean(role, d.roles)
                meant.update(difflib.get_close_matches(role, sorted(d.roles), n=1, cutoff=0.6))
                listed = f"CB '{d.name}' has roles: " + ", ".join(d.roles)
                sink.error(kn.mark if kn else node.mark, "unknown-role",
                           f"unknown role '{role}'",
                           hint=f"{guess} ({listed})" if guess else listed,
                           key_path=f"{where}.roles.{role}")
        # a role written misspelt is not missing too: its unknown-role says it all
        missing = [r for r in d.roles if r not in roles and r not in meant]
        if missing:
            sink.error(_at(rnode, node), "cb-protocol-role",
                       f"say which protocol role each CB role drives: "
                       f"{', '.join(missing)} {'is' if len(missing) == 1 else 'are'} missing",
                       key_path=f"{where}.roles")


def _parse_params(node: Node, where: str, sink: Diagnostics) -> dict[str, ParamDecl]:
    out: dict[str, ParamDecl] = {}
    if not isinstance(node, MapNode):
        sink.error(node.mark, "type", "'params' is a mapping of parameter names", key_path=where)
        return out
    for name, decl in node.items():
        key = node.key_node(name)
        mark = key.mark if key else node.mark
        kind_node = decl if isinstance(decl, ScalarNode) else (
            decl.get("kind") if isinstance(decl, MapNode) else None)
        kind = getattr(kind_node, "value", None)
        if kind not in PARAM_KINDS:
            out[name] = ParamDecl(name, "any", _REQUIRED, mark)  # declared, if badly
            sink.error(_at(kind_node, decl), "param-kind",
                       f"parameter '{name}' needs a kind: one of {', '.join(PARAM_KINDS)}",
                       hint=did_you_mean(str(kind), PARAM_KINDS), key_path=f"{where}.{name}")
            continue
        default: Any = _REQUIRED
        if isinstance(decl, MapNode):
            check_keys(decl, PARAM_DECL, sink, f"{where}.{name}")
            dnode = decl.get("default")
            if dnode is not None:
                default = _param_value(Param(kind), dnode, f"{where}.{name}.default", sink)
        out[name] = ParamDecl(name, str(kind), default, mark)
    return out


# -- small helpers ----------------------------------------------------------------------
def _describe(node: Node) -> str:
    if isinstance(node, ScalarNode):
        return f"{type(node.value).__name__} {node.value!r}"
    return "a list" if isinstance(node, SeqNode) else "a mapping"


def _number(node: Node, where: str, sink: Diagnostics, *, positive: bool = False) -> float | None:
    v = getattr(node, "value", None)
    if not isinstance(node, ScalarNode) or isinstance(v, bool) or not isinstance(v, int | float):
        sink.error(node.mark, "param-type", f"expected a number, got {_describe(node)}",
                   key_path=where)
        return None
    if positive and not v > 0:
        sink.error(node.mark, "param-range", f"expected a number > 0, got {v!r}", key_path=where)
        return None
    return float(v)


_KIND_WORDS = {"type": "an object type name (a string)",
               "message": "a message type name (a string)", "float": "a number",
               "int": "a whole number", "bool": "true or false", "str": "a string"}


def _param_value(param: Param, node: Node, where: str, sink: Diagnostics) -> Any:
    """A literal value for a parameter of ``param.kind`` (None after an error)."""
    if not isinstance(node, ScalarNode):
        if param.kind == "strs" and isinstance(node, SeqNode):
            vals = [getattr(n, "value", None) for n in node.items]
            if all(isinstance(v, str) for v in vals):
                return vals
        sink.error(node.mark, "param-type", f"expected {param.kind}, got {_describe(node)}",
                   key_path=where)
        return None
    v = node.value
    ok = {
        "float": isinstance(v, int | float) and not isinstance(v, bool),
        "int": isinstance(v, int) and not isinstance(v, bool),
        "bool": isinstance(v, bool),
    }.get(param.kind, isinstance(v, str))
    if not ok:
        sink.error(node.mark, "param-type",
                   f"expected {_KIND_WORDS.get(param.kind, param.kind)}, got {_describe(node)}",
                   key_path=where)
        return None
    if param.kind == "float":
        v = float(v)  # type: ignore[arg-type]
        if not math.isfinite(v) or (param.min is not None and v < param.min) or (
                param.max is not None and v > param.max):
            sink.error(node.mark, "param-range", f"{v!r} is out of range for {where}",
                       key_path=where)
            return None
    return v


# -- expansion into tree specs -------------------------------------------------------------
#: The words ``to:`` takes besides an expression: everyone, and my partner.
RECIPIENT_WORDS: Final[tuple[str, ...]] = ("*", "partner")


@dataclass
class _Fields:
    """A ``fields:`` mapping as written, until the message kind is known."""

    node: MapNode
    items: dict[str, Node]
    scope: _Scope


@dataclass
class _Scope:
    """Where expansion is: the behaviour being expanded and its bound parameters."""

    behaviour: BehaviourDef
    bindings: dict[str, Any]
    stack: tuple[str, ...]


class Expander:
    """Turns behaviour definitions into :mod:`mapfocus.lang.treespec` trees, checking
    references, parameters, composition cycles and composite arities."""

    def __init__(self, behaviours: BehaviourSet, sink: Diagnostics, *,
                 actions: ActionRegistry = DEFAULT_ACTIONS) -> None:
        self.b, self.sink, self.actions = behaviours, sink, actions
        self.conditions: list[tuple[str, ScalarNode, _Scope]] = []
        #: Expression-valued action arguments met (``fields:`` and ``to:`` of
        #: ``send``, ...), with their key paths: compiled by the rule checker.
        self.expressions: list[tuple[str, ExprValue, str]] = []  # and the code of a bad type
        self._cycles: set[frozenset[str]] = set()
        self._protocol_checked: set[str] = set()
        self._protocol_params: dict[str, tuple[str, dict[str, Any]]] = {}  # protocol -> CB, with

    def expand(self, name: str, args: Mapping[str, Any] | None = None, *,
               at: Mark | None = None, stack: tuple[str, ...] = (),
               placeholders: bool = False) -> spec.Node | None:
        """The spec of behaviour ``name`` called with ``args``.

        With ``placeholders``, required parameters that ``args`` lacks are bound
        to :class:`Placeholder` s, so that a definition is checked on its own.
        """
        d = self.b.defs.get(name)
        if d is None:
            return None
        if name in stack:
            cycle = stack[stack.index(name):]
            if frozenset(cycle) not in self._cycles:  # one report per cycle
                self._cycles.add(frozenset(cycle))
                chain = " -> ".join([*cycle, name])
                self.sink.error(at or d.mark, "behaviour-cycle", f"behaviour cycle: {chain}",
                                key_path=f"{d.layer}.{d.name}")
            return None
        bindings = self._bind(d, args or {}, at or d.mark, placeholders=placeholders)
        if bindings is None:
            return None
        scope = _Scope(d, bindings, (*stack, name))
        if d.layer == "llb":
            return self._llb(d, scope)
        if d.layer == "hlb":
            if d.tree is None:  # reported where it was parsed
                return None
            inner = self._node(d.tree, scope, f"hlb.{d.name}.tree")
            # The call is kept (never compared) so that exporters show a subtree.
            return None if inner is None else _named(inner, d.name,
                                                     spec.SubtreeCall(d.name, dict(bindings)))
        return self._cb_role_tree(d, scope)

    def _bind(self, d: BehaviourDef, args: Mapping[str, Any], at: Mark, *,
              placeholders: bool = False) -> dict[str, Any] | None:
        out: dict[str, Any] = {}
        ok = True
        where = f"{d.layer}.{d.name}"
        for key, value in args.items():
            if key not in d.params:
                self.sink.error(at, "unknown-param", f"behaviour '{d.name}' has no parameter "
                                f"'{key}'", hint=did_you_mean(key, d.params),
                                key_path=f"{where}.params")
                ok = False
            else:
                out[key] = value
        for key, decl in d.params.items():
            if key in out:
                continue
            if not decl.required:
                out[key] = decl.default
            elif placeholders:  # checking the definition on its own, before any call
                out[key] = Placeholder(decl.kind)
            else:
                self.sink.error(at, "missing-param",
                                f"behaviour '{d.name}' needs parameter '{key}' ({decl.kind})",
                                key_path=f"{where}.params.{key}")
                ok = False
        return out if ok else None

    def _llb(self, d: BehaviourDef, scope: _Scope) -> spec.Node | None:
        if d.action is None:
            return None
        params = self._action_params(d.action, d.action_mark or d.mark, d.with_, scope,
                                     f"llb.{d.name}", report_missing=not d.misspelt)
        return None if params is None else spec.Leaf(d.name, "action", d.action, params,
                                                     d.action_mark)

    def _action_params(self, action: str, mark: Mark, with_: MapNode | None, scope: _Scope,
                       where: str, *, report_missing: bool = True) -> dict[str, Any] | None:
        pspec = self.actions.spec(action)
        if pspec is None:
            self.sink.error(mark, "unknown-primitive", f"unknown action primitive '{action}'",
                            hint=did_you_mean(action, self.actions.names()),
                            key_path=f"{where}.action")
            return None
        out: dict[str, Any] = {}
        ok = True
        given = dict(with_.items()) if with_ is not None else {}
        for key, node in given.items():
            param = pspec.get(key)
            path = f"{where}.with.{key}"
            if param is None:
                kn = with_.key_node(key) if with_ is not None else None
                self.sink.error(kn.mark if kn else node.mark, "unknown-param",
                                f"action '{action}' has no parameter '{key}'",
                                hint=did_you_mean(key, pspec), key_path=path)
                ok = False
                continue
            if param.kind in ("fields", "recipient"):
                value = self._message_arg(param, node, scope, path)
            else:
                value = self._value(param, node, scope, path)
            ok = ok and value is not None
            out[key] = value
        if ok:
            ok = self._check_fields(action, pspec, out, given, with_, mark, where)
        if ok:
            ok = self._check_protocol_ports(action, out, given, where)
        if ok:
            self._variable_results(out)
        for key, param in pspec.items():
            if param.required and key not in given:
                ok = False
                if not report_missing:
                    continue
                self.sink.error(with_.mark if with_ is not None else mark, "missing-param",
                                f"action '{action}' needs parameter '{key}' ({param.kind})",
                                key_path=f"{where}.with.{key}")
                ok = False
        return out if ok else None

    def _variable_results(self, out: dict[str, Any]) -> None:
        """Give each expression whose ``result`` is ``=NAME`` (``set``'s ``value``)
        the kind of the variable that parameter NAME names, here and in
        :attr:`expressions`, so that it is checked against that kind."""
        for key, value in out.items():
            if not (isinstance(value, ExprValue) and value.result
                    and value.result.startswith("=")):
                continue
            decl = self.b.variables.get(str(out.get(value.result[1:])))
            typed = replace(value, result=None if decl is None else decl.kind)
            out[key] = typed
            self.expressions = [(w, typed if v is value else v, c)
                                for w, v, c in self.expressions]

    # -- messages with fields -------------------------------------------------------
    def _expr(self, node: ScalarNode, result: str | None, scope: _Scope, where: str,
              type_code: str = "expr-type") -> ExprValue:
        """``node``'s expression, kept to be compiled with the rules' types."""
        value = ExprValue(expr_text(node), node, result,
                          {k: p.kind for k, p in scope.behaviour.params.items()},
                          dict(scope.bindings))
        self.expressions.append((where, value, type_code))
        return value

    def _message_arg(self, param: Param, node: Node, scope: _Scope, where: str) -> Any:
        """A ``recipient`` (``"*"``, ``partner`` or an id expression) or the
        ``fields`` mapping (field -> expression; its values are typed against
        the message declaration by :meth:`_check_fields`)."""
        if param.kind == "recipient":
            if not isinstance(node, ScalarNode):
                self.sink.error(node.mark, "param-type", "'to' is \"*\" (everyone), partner, "
                                "or an expression giving a robot id", key_path=where)
                return None
            if node.value in RECIPIENT_WORDS:
                return node.value
            return self._expr(node, "id", scope, where)
        if not isinstance(node, MapNode):
            self.sink.error(node.mark, "param-type", "'fields' is a mapping of field names "
                            "to expressions", key_path=where)
            return None
        out: dict[str, Node] = {}
        for key, value in node.items():
            if not isinstance(value, ScalarNode):
                self.sink.error(value.mark, "param-type", f"field '{key}' is an expression "
                                f"(a string, number or boolean), got {_describe(value)}",
                                key_path=f"{where}.{key}")
                return None
            out[key] = value
        return _Fields(node, out, scope)

    def _check_fields(self, action: str, pspec: Mapping[str, Param], out: dict[str, Any],
                      given: Mapping[str, Node], with_: MapNode | None, mark: Mark,
                      where: str) -> bool:
        """Check ``fields`` against the declaration of the kind that the
        ``message`` parameter names: no unknown field, none missing, each of
        its declared kind. The mapping becomes field -> :class:`ExprValue`."""
        for key, param in pspec.items():
            written = out.get(key)
            if param.kind != "fields" or not isinstance(written, _Fields):
                continue
            kind = next((out.get(k) for k, p in pspec.items() if p.kind == "message"), None)
            mtype = self.b.types.message_types.get(kind) if isinstance(kind, str) else None
            path = f"{where}.with.{key}"
            declared = mtype.fields if mtype is not None else None  # None: any message
            ok = True
            values: dict[str, ExprValue] = {}
            for name, node in written.items.items():
                spec_ = None if declared is None else declared.get(name)
                if declared is not None and spec_ is None:
                    kn = written.node.key_node(name)
                    self.sink.error((kn or node).mark, "message-unknown-field",
                                    f"message '{kind}' has no field '{name}'",
                                    hint=did_you_mean(name, declared) or (
                                        f"its fields: {', '.join(declared)}" if declared
                                        else "it declares no fields"),
                                    key_path=f"{path}.{name}")
                    ok = False
                    continue
                assert isinstance(node, ScalarNode)
                values[name] = self._expr(node, None if spec_ is None else spec_.kind,
                                          written.scope, f"{path}.{name}",
                                          "message-field-type")
            if declared is not None and any(f not in written.items for f in declared):
                missing = [f"'{f}' ({s.kind})" for f, s in declared.items()
                           if f not in written.items]
                self.sink.error(written.node.mark, "message-missing-field",
                                f"message '{kind}' needs field{'s' if len(missing) > 1 else ''} "
                                + ", ".join(missing), key_path=path)
                ok = False
            if not ok:
                return False
            out[key] = values
        return True

    def _value(self, param: Param, node: Node, scope: _Scope, where: str) -> Any:
        if param.kind == "expr":  # evaluated when the action runs: kept as written
            if not isinstance(node, ScalarNode):
                self.sink.error(node.mark, "param-type", "expected an expression (a string, "
                                f"number or boolean), got {_describe(node)}", key_path=where)
                return None
            return self._expr(node, param.result, scope, where)
        if isinstance(node, ScalarNode) and isinstance(node.value, str) and \
                node.value.startswith("$"):
            pname = node.value[1:]
            decl = scope.behaviour.params.get(pname)
            if decl is None:
                self.sink.error(node.mark, "unknown-param",
                                f"behaviour '{scope.behaviour.name}' declares no parameter "
                                f"'{pname}'", hint=did_you_mean(pname, scope.behaviour.params),
                                key_path=where)
                return None
            if decl.kind not in (param.kind, "any") and not (
                    decl.kind == "int" and param.kind == "float"):
                self.sink.error(node.mark, "param-type",
                                f"'${pname}' is a {decl.kind} parameter; this value must be "
                                f"{_KIND_WORDS.get(param.kind, param.kind)}", key_path=where)
                return None
            value = scope.bindings.get(pname)
            if isinstance(value, Placeholder):
                return value  # checked on its own: any value of the declared kind
        else:
            value = _param_value(param, node, where, self.sink)
            if value is None:
                return None
        return self._check_named(param, value, node, where)

    def _check_protocol_ports(self, action: str, out: Mapping[str, Any],
                              given: Mapping[str, Node], where: str) -> bool:
        """An action that drives a protocol names one that is declared, one of
        its roles, and that role's inputs and states (its manifest's ports)."""
        if "protocol" not in out or "role" not in out:
            return True
        name, role = out["protocol"], out["role"]
        if isinstance(name, Placeholder) or isinstance(role, Placeholder):
            return True  # a parameter of the behaviour: checked where it is bound
        at = dict(given)
        proto = self.b.protocols.get(str(name))
        if proto is None:
            declared = self.b.protocols
            self._port_error(at.get("protocol"), "unknown-protocol",
                             f"unknown protocol '{name}'", did_you_mean(str(name), declared) or (
                                 "protocols: " + ", ".join(declared) if declared else
                                 "declare it under 'protocols:' (or import a file that does, "
                                 "e.g. behaviours/recruit.yaml)"), f"{where}.with.protocol")
            return False
        spec_ = proto.roles.get(str(role))
        if spec_ is None:
            self._port_error(at.get("role"), "unknown-role",
                             f"protocol '{proto.name}' has no role '{role}'",
                             did_you_mean(str(role), proto.roles)
                             or f"its roles: {', '.join(proto.roles)}", f"{where}.with.role")
            return False
        inputs = sorted({t.name for t in [*(t for s in spec_.states.values() for t in s.on),
                                          *spec_.any] if t.trigger == "input" and t.name})
        ok = True
        for key, what in self.actions.manifest(action).ports.items():
            value = out.get(key)
            if not isinstance(value, str) or not value:
                continue  # left out (a default of '' means: none)
            known = inputs if what == "input" else list(spec_.states)
            if value not in known:
                code = "protocol-unknown-input" if what == "input" else "protocol-unknown-state"
                self._port_error(at.get(key), code,
                                 f"role '{spec_.name}' of protocol '{proto.name}' has no "
                                 f"{what} '{value}'", did_you_mean(value, known)
                                 or f"its {what}s: {', '.join(known) or 'none'}",
                                 f"{where}.with.{key}")
                ok = False
        return ok

    def _port_error(self, node: Node | None, code: str, message: str, hint: str | None,
                    where: str) -> None:
        mark = node.mark if node is not None else Mark("<defaults>")
        self.sink.error(mark, code, message, hint=hint, key_path=where)

    def _check_named(self, param: Param, value: Any, node: Node, where: str) -> Any:
        types = self.b.types
        if param.kind == "type" and value not in types.object_types:
            self.sink.error(node.mark, "unknown-type", f"unknown object type '{value}'",
                            hint=did_you_mean(str(value), types.object_types), key_path=where)
            return None
        if param.kind == "variable" and value not in self.b.variables:
            known = self.b.variables
            self.sink.error(node.mark, "unknown-variable", f"unknown variable '{value}'",
                            hint=did_you_mean(str(value), known) or (
                                f"declared variables: {', '.join(sorted(known))}" if known
                                else "declare it under 'variables:' in a rule or behaviour "
                                     "file"), key_path=where)
            return None
        if param.kind == "message" and value not in types.message_types:
            self.sink.error(node.mark, "unknown-message", f"unknown message type '{value}'",
                            hint=did_you_mean(str(value), types.message_types),
                            key_path=where)
            return None
        return value

    # -- tree nodes ---------------------------------------------------------------------
    def _node(self, node: Node, scope: _Scope, where: str) -> spec.Node | None:
        if isinstance(node, ScalarNode) and isinstance(node.value, str):
            return self._reference(node.value, {}, node, node.mark, scope, where)
        if not isinstance(node, MapNode) or len(node) == 0:
            self.sink.error(node.mark, "tree-node",
                            "a tree node is a behaviour name or a one-key mapping (sequence, "
                            "selector, parallel, a decorator, condition, action, or a "
                            "behaviour with arguments)", key_path=where)
            return None
        keys = node.keys()
        if "action" in keys:
            return self._inline_action(node, scope, where)
        if len(keys) != 1:
            self.sink.error(node.mark, "tree-node", "a tree node mapping has exactly one key, "
                            f"got {', '.join(keys)}", key_path=where)
            return None
        (key, body), = node.items()
        kmark = node.key_node(key).mark  # type: ignore[union-attr]
        path = f"{where}.{key}"
        if key == "condition":
            return self._condition(body, scope, path)
        if key in COMPOSITE_ALIASES:
            return self._composite(COMPOSITE_ALIASES[key], body, kmark, scope, path)
        if key in spec.DECORATORS:
            return self._decorator(key, body, kmark, scope, path)
        return self._reference(key, body, node, kmark, scope, path)

    def _reference(self, name: str, args_node: Node | dict[str, Any], node: Node, mark: Mark,
                   scope: _Scope, where: str) -> spec.Node | None:
        d = self.b.defs.get(name)
        if d is None:
            candidates = [*self.b.defs, *TREE_KEYWORDS]
            self.sink.error(mark, "unknown-behaviour", f"unknown behaviour '{name}'",
                            hint=did_you_mean(name, candidates), key_path=where)
            return None
        if d.layer == "cb":
            self.sink.error(mark, "cb-in-tree", f"'{name}' is a CB: the Selector runs "
                            "cooperative behaviours, trees cannot call them", key_path=where)
            return None
        args: dict[str, Any] = {}
        if isinstance(args_node, MapNode):
            for key, value in args_node.items():
                decl = d.params.get(key)
                if decl is None:
                    kn = args_node.key_node(key)
                    self.sink.error(kn.mark if kn else args_node.mark, "unknown-param",
                                    f"behaviour '{name}' has no parameter '{key}'",
                                    hint=did_you_mean(key, d.params), key_path=f"{where}.{key}")
                    return None
                v = self._value(Param(decl.kind), value, scope, f"{where}.{key}")  # type: ignore[arg-type]
                if v is None:
                    return None
                args[key] = v
        elif isinstance(args_node, Node) and not (
                isinstance(args_node, ScalarNode) and args_node.value is None):
            self.sink.error(args_node.mark, "type", f"arguments of '{name}' are a mapping",
                            key_path=where)
            return None
        return self.expand(name, args, at=mark, stack=scope.stack)

    def _inline_action(self, node: MapNode, scope: _Scope, where: str) -> spec.Node | None:
        check_keys(node, INLINE_ACTION, self.sink, where)
        action = node.get("action")
        if not (isinstance(action, ScalarNode) and isinstance(action.value, str)):
            self.sink.error(node.mark, "type", "'action' names a primitive", key_path=where)
            return None
        with_ = node.get("with")
        if with_ is not None and not isinstance(with_, MapNode):
            self.sink.error(with_.mark, "type", "'with' is a mapping", key_path=f"{where}.with")
            return None
        params = self._action_params(action.value, action.mark, with_, scope, where)
        label = node.get("name")
        name = label.value if isinstance(label, ScalarNode) and isinstance(label.value, str) \
            else action.value
        return None if params is None else spec.Leaf(name, "action", action.value, params,
                                                     action.mark)

    def _condition(self, body: Node, scope: _Scope, where: str) -> spec.Node | None:
        if not (isinstance(body, ScalarNode) and isinstance(body.value, str)):
            self.sink.error(body.mark, "type", "a condition is an expression (a string)",
                            key_path=where)
            return None
        self.conditions.append((where, body, scope))
        return spec.Leaf(_short(body.value), "condition", body.value, dict(scope.bindings),
                         body.mark)

    def _composite(self, kind: spec.CompositeKind, body: Node, mark: Mark, scope: _Scope,
                   where: str) -> spec.Node | None:
        if not isinstance(body, MapNode):
            self.sink.error(body.mark, "type", f"'{kind}' takes a mapping with 'children'",
                            key_path=where)
            return None
        declared = COMPOSITE_BODIES[kind]
        check_keys(body, declared, self.sink, where)
        children = body.get("children")
        if not isinstance(children, SeqNode) or not children.items:
            self.sink.error(_at(children, body), "children-count",
                            f"a {kind} needs a non-empty list of 'children'",
                            key_path=f"{where}.children")
            return None
        kwargs: dict[str, Any] = {}
        if kind == "parallel":
            policy = getattr(body.get("policy"), "value", declared.fields["policy"].default)
            if policy not in _POLICIES:
                self.sink.error(body.get("policy").mark, "enum",  # type: ignore[union-attr]
                                "policy is " + " or ".join(_POLICIES),
                                hint=did_you_mean(str(policy), _POLICIES),
                                key_path=f"{where}.policy")
                return None
            sync = getattr(body.get("synchronise"), "value",
                           declared.fields["synchronise"].default)
            kwargs.update(policy=policy, synchronise=bool(sync))
        else:
            memory = body.get("memory")
            if not (isinstance(memory, ScalarNode) and isinstance(memory.value, bool)):
                self.sink.error(_at(memory, body), "memory",
                                f"a {kind} must say 'memory: true' or 'memory: false'",
                                hint="with memory a RUNNING child is resumed; without, "
                                     "every tick starts again from the first child",
                                key_path=f"{where}.memory")
                return None
            kwargs["memory"] = memory.value
        built = [self._node(c, scope, f"{where}.children[{i}]")
                 for i, c in enumerate(children.items)]
        if any(b is None for b in built):
            return None
        label = getattr(body.get("name"), "value", None) or kind
        return spec.Composite(str(label), kind, tuple(b for b in built if b is not None),
                              mark=mark, **kwargs)

    def _decorator(self, kind: spec.DecoratorKind, body: Node, mark: Mark, scope: _Scope,
                   where: str) -> spec.Node | None:
        pname = spec.DECORATOR_PARAMS.get(kind)
        param: float | int | None = None
        bad_param = False
        if pname is None:
            child_node: Node = body
            if isinstance(body, SeqNode):
                self.sink.error(body.mark, "children-count",
                                f"'{kind}' decorates exactly one child, got a list",
                                key_path=where)
                return None
        else:
            if not isinstance(body, MapNode):
                self.sink.error(body.mark, "type", f"'{kind}' takes {{{pname}: ..., child: ...}}",
                                key_path=where)
                return None
            declared = _PARAM_BODIES[kind]
            check_keys(body, declared, self.sink, where)
            pnode = body.get(pname)
            if pnode is None:
                self.sink.error(body.mark, "missing-param", f"'{kind}' needs '{pname}'",
                                key_path=f"{where}.{pname}")
                return None
            num = _number(pnode, f"{where}.{pname}", self.sink, positive=True)
            # A bad parameter still lets the child be checked: its own errors
            # are reported in the same run, not one fix later.
            bad_param = num is None
            if num is not None and isinstance(declared.fields[pname].schema, Int):
                if num != int(num):
                    self.sink.error(pnode.mark, "param-type", f"'{pname}' is a whole number",
                                    key_path=f"{where}.{pname}")
                    bad_param = True
                param = int(num)
            else:
                param = num
            found = body.get("child")
            if found is None:
                self.sink.error(body.mark, "children-count", f"'{kind}' needs a 'child'",
                                key_path=f"{where}.child")
                return None
            child_node = found
        child = self._node(child_node, scope, f"{where}.child" if pname else where)
        if child is None or bad_param:
            return None
        return spec.Decorator(kind, kind, child, param, mark)

    # -- cooperative behaviours ---------------------------------------------------------------
    def _cb_role_tree(self, d: BehaviourDef, scope: _Scope) -> spec.Node | None:
        """A CB expands, for each role, into recruitment then the role's behaviour
        guarded by the abort conditions; :meth:`role_spec` picks one role."""
        return self.role_spec(d, next(iter(d.roles)), scope) if d.roles else None

    def _check_protocol(self, d: BehaviourDef) -> None:
        """The protocol a CB uses exists, with the roles and parameters it
        names (once per CB)."""
        if d.name in self._protocol_checked or d.protocol_node is None:
            return
        self._protocol_checked.add(d.name)
        node, where = d.protocol_node, f"cb.{d.name}.protocol"
        name = d.protocol.get("use")
        proto = self.b.protocols.get(name) if isinstance(name, str) else None
        if proto is None:
            if isinstance(name, str):
                self.sink.error(_at(node.get("use"), node), "unknown-protocol",
                                f"unknown protocol '{name}'",
                                hint=did_you_mean(name, self.b.protocols) or (
                                    "protocols: " + ", ".join(self.b.protocols)
                                    if self.b.protocols else
                                    "declare it under 'protocols:' (or import a file that "
                                    "does, e.g. behaviours/recruit.yaml)"),
                                key_path=f"{where}.use")
            return
        rnode = node.get("roles")
        for cb_role, prole in dict(d.protocol.get("roles") or {}).items():
            if prole not in proto.roles:
                at = rnode.get(cb_role) if isinstance(rnode, MapNode) else None
                self.sink.error(_at(at, node), "unknown-role",
                                f"protocol '{proto.name}' has no role '{prole}'",
                                hint=did_you_mean(prole, proto.roles) or
                                f"its roles: {', '.join(proto.roles)}",
                                key_path=f"{where}.roles.{cb_role}")
        wnode = node.get("with")
        given = dict(d.protocol.get("with") or {})
        first = self._protocol_params.setdefault(proto.name, (d.name, given))
        if first[1] != given:
            # A robot runs one session of a protocol, made with the first CB's parameters.
            self.sink.error(_at(wnode, node), "protocol-params-conflict",
                            f"CB '{d.name}' gives protocol '{proto.name}' other parameters "
                            f"than CB '{first[0]}' does: a robot runs one session of a protocol",
                            hint=f"give both the same 'with:' ({first[1]}), or declare a second "
                                 "protocol", key_path=f"{where}.with")
        for key in given:
            if key not in proto.params:
                kn = wnode.key_node(key) if isinstance(wnode, MapNode) else None
                self.sink.error(kn.mark if kn else node.mark, "protocol-unknown-param",
                                f"protocol '{proto.name}' has no parameter '{key}'",
                                hint=did_you_mean(key, proto.params) or (
                                    f"its parameters: {', '.join(proto.params)}"
                                    if proto.params else "it declares none"),
                                key_path=f"{where}.with.{key}")

    def role_spec(self, d: BehaviourDef, role: str, scope: _Scope | None = None
                  ) -> spec.Node | None:
        """The tree a robot runs in ``role`` of CB ``d``.

        ``Selector(complete?, Parallel(mate present?, <role behaviour>))``,
        under a clock timeout when ``abort.timeout`` is set (impatience). The
        role behaviour drives the CB's protocol (call, answer, confirm);
        ``cb_protocol`` runs the protocol for this robot and fails when the
        protocol role this CB role drives enters a state that ``aborts``
        (its mate was lost), which aborts the CB for this robot.
        """
        scope = scope or _Scope(d, {k: p.default for k, p in d.params.items()}, (d.name,))
        self._check_protocol(d)
        r = d.roles.get(role)
        if r is None or r.runs is None:
            return None
        body = self._node(r.runs, scope, f"cb.{d.name}.roles.{role}.runs")
        if body is None:
            return None
        roles = d.protocol.get("roles") or {}
        watch = spec.Leaf("mate present?", "action", "cb_protocol",
                          {"protocol": str(d.protocol.get("use", "")), "cb": d.name,
                           "role": str(roles.get(role, role)),
                           "params": dict(d.protocol.get("with") or {})}, r.mark)
        run = spec.Composite(f"{d.name}/{role}", "parallel", (watch, body),
                             policy="success_on_one", synchronise=False, mark=r.mark)
        children: tuple[spec.Node, ...] = (run,)
        complete = r.complete or d.complete
        if complete is not None:
            where = f"cb.{d.name}.roles.{role}.complete" if r.complete else f"cb.{d.name}.complete"
            self.conditions.append((where, complete, scope))
            done = spec.Leaf("complete?", "condition", str(complete.value),
                             dict(scope.bindings), complete.mark)
            children = (done, run)
        tree: spec.Node = spec.Composite(f"{d.name} as {role}", "selector", children,
                                         memory=False, mark=r.mark)
        if "timeout" in d.abort:
            tree = spec.Decorator(f"impatience {d.abort['timeout']:g}s", "timeout", tree,
                                  d.abort["timeout"], r.mark)
        return tree


def _named(node: spec.Node, name: str, call: spec.SubtreeCall | None = None) -> spec.Node:
    if isinstance(node, spec.Composite):
        return spec.Composite(name, node.kind, node.children, node.memory, node.policy,
                              node.synchronise, node.mark, call)
    if isinstance(node, spec.Decorator):
        return spec.Decorator(name, node.kind, node.child, node.param, node.mark, call)
    if isinstance(node, spec.Leaf):
        return spec.Leaf(name, node.kind, node.key, node.params, node.mark, call)
    return node


def _short(text: str, limit: int = 40) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _at(node: Node | None, fallback: Node) -> Mark:
    """Where to report: ``node`` when it exists (even an empty mapping), else ``fallback``."""
    return fallback.mark if node is None else node.mark
