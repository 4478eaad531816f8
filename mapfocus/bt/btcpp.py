"""BehaviorTree.CPP format-4 XML: export a tree spec, number its nodes as
Groot2 does, make the port-free copy behaviortreepy can tick, and import.

The export writes ``<root BTCPP_format="4" main_tree_to_execute=...>`` with
one ``<BehaviorTree ID>`` per tree, every HLB that was expanded inline as a
``<SubTree ID>`` (its arguments as the SubTree's port values), and a
``<TreeNodesModel>`` declaring every action, condition and custom node used,
with typed ports built from the action manifests:

>>> from mapfocus.lang.treespec import Composite, Decorator, Leaf
>>> tree = Composite("top", "sequence", memory=True, children=(
...     Leaf("near?", "condition", "any item where distance < 1"),
...     Decorator("inverter", "inverter", Leaf("W", "action", "wait", {"seconds": 0.5}))))
>>> print(export_xml([("Main", tree)], model=False))
<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence name="top">
      <MFCondition name="near?" expression="any item where distance &lt; 1"/>
      <Inverter name="inverter">
        <wait name="W" seconds="0.5"/>
      </Inverter>
    </Sequence>
  </BehaviorTree>
</root>

Which kind becomes which node, and why some have no BT.CPP counterpart, is
:data:`MAPPING` (``docs/btcpp-groot2.md`` has the table). Only kinds whose
per-tick status traces are the same in BT.CPP and in py_trees map onto a
BT.CPP built-in (``tests/test_btcpp_engine.py`` ticks both and compares); the
others are declared custom nodes with the ``MF`` prefix.

Node uids (:func:`tree_xml_with_uids`) are BT.CPP's: nodes numbered from 1
in creation order, which is depth-first pre-order over the tree with every
subtree expanded where it is called, the ``SubTree`` node itself counted just
before the root of its subtree.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any
from xml.sax.saxutils import quoteattr

from mapfocus.diagnostics import Diagnostics, Mark, did_you_mean
from mapfocus.errors import ConfigError
from mapfocus.focus.metrics import Param
from mapfocus.lang.behaviourfiles import BehaviourSet, Expander, Placeholder
from mapfocus.lang.manifests import DEFAULT_ACTIONS, ActionRegistry
from mapfocus.lang.treespec import Composite, Decorator, Leaf, Node, SubtreeCall

__all__ = [
    "CUSTOM_NODES",
    "DECISION_PRIMITIVE",
    "IDLE_PRIMITIVE",
    "MAPPING",
    "PORT_TYPES",
    "NodeModel",
    "PortModel",
    "ScriptedNode",
    "behaviour_trees",
    "check_model",
    "export_xml",
    "import_xml",
    "node_id",
    "node_models",
    "port_text",
    "scripted_copy",
    "scripted_nodes",
    "tree_xml_with_uids",
    "uid_positions",
]

#: The robot compiler's own leaves (:func:`mapfocus.robot.compiler.robot_spec`).
DECISION_PRIMITIVE, IDLE_PRIMITIVE = "__decision_is__", "__idle__"

#: BT.CPP port type of each manifest parameter kind (structured values are
#: JSON text in a string port).
PORT_TYPES: Mapping[str, str] = {
    "float": "double", "int": "int", "bool": "bool",
    "str": "std::string", "type": "std::string", "message": "std::string",
    "variable": "std::string", "attribute": "std::string", "metric": "std::string",
    "expr": "std::string", "recipient": "std::string",
    "strs": "json", "attributes": "json", "metrics": "json", "fields": "json",
}

#: spec kind -> (BT.CPP node ID, why). Built-ins only where BT.CPP's status
#: trace equals py_trees'; ``MF...`` are declared custom nodes.
MAPPING: Mapping[str, tuple[str, str]] = {
    "sequence/memory": ("Sequence", "same: resumes the RUNNING child, restarts after FAILURE"),
    "sequence/reactive": ("ReactiveSequence", "same: every tick from the first child"),
    "selector/memory": ("Fallback", "same: resumes the RUNNING child"),
    "selector/reactive": ("ReactiveFallback", "same: every tick from the first child"),
    "parallel": ("MFParallel", "BT.CPP's Parallel returns as soon as a threshold is "
                 "reached, leaving later children unticked that tick; py_trees ticks "
                 "every child, then decides (FAILURE first)"),
    "inverter": ("Inverter", "same"),
    "failure_is_success": ("ForceSuccess", "same: RUNNING stays RUNNING"),
    "success_is_failure": ("ForceFailure", "same: RUNNING stays RUNNING"),
    "retry": ("MFRetry", "BT.CPP's RetryUntilSuccessful re-ticks a failed child in the "
              "same tick; py_trees returns RUNNING and retries on the next tick"),
    "repeat": ("MFRepeat", "BT.CPP's Repeat re-ticks a successful child in the same "
               "tick; py_trees returns RUNNING and repeats on the next tick"),
    "timeout": ("MFTimeout", "BT.CPP's Timeout runs on the wall clock; this one counts "
                "robot-clock seconds and fails on the first tick past them"),
    "one_shot": ("MFOneShot", "BT.CPP's RunOnce also keeps a FAILURE; py_trees' "
                 "one_shot reruns after a FAILURE and keeps only a SUCCESS"),
    "failure_is_running": ("MFFailureIsRunning", "no counterpart"),
    "success_is_running": ("KeepRunningUntilFailure", "same: SUCCESS is RUNNING, the "
                           "child restarts on the next tick"),
    "running_is_failure": ("MFRunningIsFailure", "no counterpart"),
    "running_is_success": ("MFRunningIsSuccess", "no counterpart"),
    "condition": ("MFCondition", "a condition of mapfocus's language, in port 'expression'"),
    DECISION_PRIMITIVE: ("MFDecisionIs", "the robot's guard: SUCCESS when the Selector's "
                         "decision is 'key'"),
    IDLE_PRIMITIVE: ("MFIdle", "the robot's last branch: always RUNNING"),
}


@dataclass(frozen=True)
class PortModel:
    """One port of a node model: ``<input_port name type default>doc</input_port>``."""

    name: str
    type: str
    default: str | None = None
    doc: str = ""


@dataclass(frozen=True)
class NodeModel:
    """One ``<TreeNodesModel>`` entry: its element (Action, Condition, Control,
    Decorator, SubTree), ID and ports."""

    element: str
    id: str
    ports: tuple[PortModel, ...] = ()
    doc: str = ""


def _port(name: str, type_: str, doc: str = "", default: str | None = None) -> PortModel:
    return PortModel(name, type_, default, doc)


#: The custom nodes mapfocus declares, by ID.
CUSTOM_NODES: Mapping[str, NodeModel] = {m.id: m for m in (
    NodeModel("Control", "MFParallel", (
        _port("policy", "std::string", "success_on_all or success_on_one"),
        _port("synchronise", "bool", "skip the children that already succeeded")),
        "py_trees' Parallel: ticks every child, then FAILURE if one failed, else "
        "SUCCESS by the policy, else RUNNING"),
    NodeModel("Decorator", "MFRetry", (_port("attempts", "int", "failures tolerated"),),
              "FAILURE is RUNNING until the attempts-th failure (one per tick)"),
    NodeModel("Decorator", "MFRepeat", (_port("times", "int", "successes required"),),
              "SUCCESS is RUNNING until the times-th success (one per tick)"),
    NodeModel("Decorator", "MFTimeout", (
        _port("seconds", "double", "robot-clock seconds"),),
        "FAILURE (halting the child) on the first tick the child is still RUNNING "
        "more than seconds of robot clock after it started"),
    NodeModel("Decorator", "MFOneShot", (), "after the child's first SUCCESS, "
              "SUCCESS without ticking it again"),
    NodeModel("Decorator", "MFFailureIsRunning", (), "child FAILURE is RUNNING"),
    NodeModel("Decorator", "MFRunningIsFailure", (), "child RUNNING is FAILURE"),
    NodeModel("Decorator", "MFRunningIsSuccess", (), "child RUNNING is SUCCESS"),
    NodeModel("Condition", "MFCondition", (
        _port("expression", "std::string", "a condition of mapfocus's language"),),
        "SUCCESS when the expression holds on the robot's focused map"),
    NodeModel("Condition", "MFDecisionIs", (
        _port("key", "std::string", "a behaviour key of the Selector"),),
        "SUCCESS when the robot's Selector decided key"),
    NodeModel("Action", "MFIdle", (), "always RUNNING"),
)}

#: The built-in BT.CPP nodes the export uses, and their ports.
_BUILTINS: Mapping[str, NodeModel] = {m.id: m for m in (
    NodeModel("Control", "Sequence"), NodeModel("Control", "ReactiveSequence"),
    NodeModel("Control", "Fallback"), NodeModel("Control", "ReactiveFallback"),
    NodeModel("Decorator", "Inverter"), NodeModel("Decorator", "ForceSuccess"),
    NodeModel("Decorator", "ForceFailure"), NodeModel("Decorator", "KeepRunningUntilFailure"),
)}
_DECORATOR_PORTS = {"retry": "attempts", "repeat": "times", "timeout": "seconds"}


# -- what each spec node becomes ------------------------------------------------------


def node_id(node: Node) -> str:
    """The BT.CPP node ID of a spec node (actions: their primitive's name).

    >>> node_id(Composite("s", "sequence", memory=False))
    'ReactiveSequence'
    >>> node_id(Decorator("r", "retry", Leaf("w", "action", "wander"), param=2))
    'MFRetry'
    """
    if isinstance(node, Composite):
        if node.kind == "parallel":
            return MAPPING["parallel"][0]
        return MAPPING[f"{node.kind}/{'memory' if node.memory else 'reactive'}"][0]
    if isinstance(node, Decorator):
        return MAPPING[node.kind][0]
    if isinstance(node, Leaf):
        if node.kind == "condition":
            return MAPPING["condition"][0]
        if node.key in (DECISION_PRIMITIVE, IDLE_PRIMITIVE):
            return MAPPING[node.key][0]
        return node.key
    raise TypeError(f"not a tree spec node: {node!r}")


def port_text(value: Any, names: Mapping[int, str] | None = None) -> str:
    """A parameter value as a port string: ``true``/``false``, numbers as
    Python writes them, expressions as their text, the rest as JSON.

    >>> port_text(True), port_text(0.4), port_text(3), port_text({"a": [1, "x"]})
    ('true', '0.4', '3', '{"a": [1, "x"]}')
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, str):
        return value
    if isinstance(value, Placeholder):  # a required parameter, unbound: a blackboard port
        return "{" + (names or {}).get(id(value), value.kind) + "}"
    text = getattr(value, "text", None)
    if isinstance(text, str):  # an ExprValue: the expression as written
        return text
    return json.dumps(_plain(value), ensure_ascii=False)



def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    text = getattr(value, "text", None)
    return text if isinstance(text, str) else str(value)


def _ports(node: Node, names: Mapping[int, str] | None = None) -> list[tuple[str, str]]:
    """The (port, value) attributes of a node, in a stable order; ``names``
    names the placeholders of unbound parameters (see :func:`port_text`)."""
    if isinstance(node, Composite):
        if node.kind == "parallel":
            return [("policy", node.policy), ("synchronise", port_text(node.synchronise))]
        return []
    if isinstance(node, Decorator):
        pname = _DECORATOR_PORTS.get(node.kind)
        return [] if pname is None or node.param is None else [(pname, port_text(node.param))]
    if isinstance(node, Leaf):
        if node.kind == "condition":
            return [("expression", node.key)]
        return [(k, port_text(v, names)) for k, v in node.params.items()]
    return []


def _call(node: Node) -> SubtreeCall | None:
    """The HLB call a node is the root of (every concrete spec node has ``call``)."""
    call: SubtreeCall | None = getattr(node, "call", None)
    return call


def _children(node: Node) -> tuple[Node, ...]:
    if isinstance(node, Composite):
        return node.children
    if isinstance(node, Decorator):
        return (node.child,)
    return ()


# -- the model ------------------------------------------------------------------------


def _action_model(name: str, actions: ActionRegistry) -> NodeModel:
    manifest = actions.find(name)
    if manifest is None:  # an unregistered action: declared without ports
        return NodeModel("Action", name)
    ports = tuple(_param_port(p, param) for p, param in manifest.params.items())
    return NodeModel("Action", name, ports, manifest.doc.split("\n\n")[0].replace("\n", " "))


def _param_port(name: str, param: Param) -> PortModel:
    default = None if param.required else port_text(param.default)
    return PortModel(name, PORT_TYPES.get(param.kind, "std::string"), default, param.doc)


def node_models(roots: Iterable[Node], *,
                actions: ActionRegistry = DEFAULT_ACTIONS) -> list[NodeModel]:
    """The models of every node the trees use that BT.CPP does not build in
    (actions, conditions, custom nodes), sorted by ID; subtrees are declared
    by :func:`export_xml` itself."""
    seen: dict[str, NodeModel] = {}
    for root in roots:
        for node in root.walk():
            nid = node_id(node)
            if nid in seen or nid in _BUILTINS:
                continue
            seen[nid] = CUSTOM_NODES.get(nid) or _action_model(nid, actions)
    return [seen[k] for k in sorted(seen)]


def _model_xml(model: NodeModel, pad: str) -> list[str]:
    head = f"{pad}<{model.element} ID={quoteattr(model.id)}"
    if not model.ports:
        return [head + "/>"]
    lines = [head + ">"]
    for p in model.ports:
        attrs = f" name={quoteattr(p.name)} type={quoteattr(p.type)}"
        if p.default is not None:
            attrs += f" default={quoteattr(p.default)}"
        doc = _text(p.doc)
        lines.append(f"{pad}  <input_port{attrs}>{doc}</input_port>" if doc
                     else f"{pad}  <input_port{attrs}/>")
    lines.append(f"{pad}</{model.element}>")
    return lines


def _text(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


# -- the trees ------------------------------------------------------------------------


@dataclass
class _Subtrees:
    """The subtrees met while writing: ID -> (call args, body), one ID per
    distinct body (a second body of the same HLB gets ``NAME~2``)."""

    bodies: dict[str, Node] = field(default_factory=dict)
    args: dict[str, dict[str, Any]] = field(default_factory=dict)
    order: list[str] = field(default_factory=list)

    def id_for(self, node: Node) -> str:
        call = _call(node)
        assert call is not None
        base = call.behaviour
        if base in self.bodies and base not in self.order and _same_body(self.bodies[base],
                                                                         node):
            return base  # written as a tree of its own
        n = 1
        while True:
            sid = base if n == 1 else f"{base}~{n}"
            known = self.bodies.get(sid)
            if known is None:
                self.bodies[sid] = node
                self.args[sid] = dict(call.args)
                self.order.append(sid)
                return sid
            if _same_body(known, node):
                return sid
            n += 1


def _same_body(a: Node, b: Node) -> bool:
    """Whether two expansions of an HLB write the same XML body (conditions
    read the call's arguments, so their own bindings do not count)."""
    return list(_body_lines(a)) == list(_body_lines(b))


def _body_lines(node: Node) -> Iterator[str]:
    yield f"{type(node).__name__} {node.name} {node_id(node)} {_ports(node)}"
    for child in _children(node):
        yield from _body_lines(child)


@dataclass
class _Writer:
    """Writes trees as XML lines; with ``uids``, numbers the nodes as BT.CPP
    does and writes one BehaviorTree per subtree *instance* (as BT.CPP's
    ``WriteTreeToXML(tree, add_metadata=true)`` does for Groot2)."""

    uids: bool
    subtrees: _Subtrees = field(default_factory=_Subtrees)
    names: dict[int, str] = field(default_factory=dict)  # placeholder -> parameter
    next_uid: int = 1
    by_uid: list[Node] = field(default_factory=list)
    #: the subtree instances met, in creation order, and each one's lines
    pending: list[str] = field(default_factory=list)
    pending_lines: dict[str, list[str]] = field(default_factory=dict)

    def tree(self, tree_id: str, root: Node, path: str = "", *, top: bool = True) -> list[str]:
        meta = f" _fullpath={quoteattr(path)}" if self.uids else ""
        lines = [f"  <BehaviorTree ID={quoteattr(tree_id)}{meta}>"]
        lines += self.node(root, "    ", path, top=top)
        lines.append("  </BehaviorTree>")
        return lines

    def node(self, node: Node, pad: str, path: str, *, top: bool = False) -> list[str]:
        if _call(node) is not None and not top:
            return self.subtree_call(node, pad, path)
        uid = self._uid(node)
        attrs = f"{node_id(node)} name={quoteattr(node.name)}{uid}"
        attrs += "".join(f" {k}={quoteattr(v)}" for k, v in _ports(node, self.names))
        kids = _children(node)
        if not kids:
            return [f"{pad}<{attrs}/>"]
        lines = [f"{pad}<{attrs}>"]
        for child in kids:
            lines += self.node(child, pad + "  ", path)
        lines.append(f"{pad}</{node_id(node)}>")
        return lines

    def subtree_call(self, node: Node, pad: str, path: str) -> list[str]:
        sid = self.subtrees.id_for(node)
        call = _call(node)
        assert call is not None
        args = "".join(f" {k}={quoteattr(port_text(v, self.names))}"
                       for k, v in call.args.items())
        if not self.uids:
            return [f"{pad}<SubTree ID={quoteattr(sid)}{args}/>"]
        uid = self.next_uid
        # BT.CPP names an unnamed subtree instance "ID::uid" below its parent's path.
        full = f"{path}/{sid}::{uid}" if path else f"{sid}::{uid}"
        line = f"{pad}<SubTree ID={quoteattr(sid)} _fullpath={quoteattr(full)}{self._uid(node)}"
        self.pending.append(full)
        # the subtree's nodes are numbered now, where BT.CPP creates them
        self.pending_lines[full] = self.tree(sid, node, full, top=True)
        return [line + f"{args}/>"]

    def _uid(self, node: Node) -> str:
        if not self.uids:
            return ""
        uid = self.next_uid
        self.next_uid += 1
        self.by_uid.append(node)
        return f" _uid=\"{uid}\""


def export_xml(trees: Sequence[tuple[str, Node]], *, main: str | None = None,
               uids: bool = False, model: bool = True,
               actions: ActionRegistry = DEFAULT_ACTIONS) -> str:
    """BT.CPP format-4 XML of ``trees`` (``(ID, root)`` pairs; the first is the
    main tree unless ``main`` names another).

    Every node whose spec carries a ``call`` (an HLB expanded inline) is
    written as ``<SubTree ID>`` with the call's arguments, and its body once
    as a ``<BehaviorTree>`` of its own. ``model`` adds the
    ``<TreeNodesModel>``: the subtrees with their arguments as ports, and
    :func:`node_models`. ``uids`` annotates every node with ``_uid`` as BT.CPP
    does for Groot2 (see :func:`tree_xml_with_uids`).
    """
    return _export(trees, main=main, uids=uids, model=model, actions=actions)[0]


def _export(trees: Sequence[tuple[str, Node]], *, main: str | None, uids: bool, model: bool,
            actions: ActionRegistry) -> tuple[str, list[Node]]:
    if not trees:
        raise ValueError("export_xml needs at least one tree")
    main_id = main or trees[0][0]
    w = _Writer(uids)
    for _, root in trees:  # an HLB expanded on its own binds each required
        call = _call(root)  # parameter to a Placeholder of its kind
        for k, v in (call.args if call is not None else {}).items():
            if isinstance(v, Placeholder):
                w.names[id(v)] = k
    for tree_id, root in trees:  # a tree that is an HLB is its subtree too
        call = _call(root)
        if call is not None and not uids:
            w.subtrees.bodies.setdefault(tree_id, root)
            w.subtrees.args.setdefault(tree_id, dict(call.args))
    lines = [f"<root BTCPP_format=\"4\" main_tree_to_execute={quoteattr(main_id)}>"]
    written: set[str] = set()
    for tree_id, root in trees:
        lines += w.tree(tree_id, root, top=True)
        written.add(tree_id)
        if uids:  # each instance's subtree, in creation order, after its tree
            lines += _flush_instances(w)
    if not uids:
        i = 0
        while i < len(w.subtrees.order):  # bodies may call further subtrees
            sid = w.subtrees.order[i]
            i += 1
            if sid not in written:
                lines += w.tree(sid, w.subtrees.bodies[sid], top=True)
                written.add(sid)
    if model:
        lines += _tree_nodes_model(w.subtrees, trees, actions)
    lines.append("</root>")
    return "\n".join(lines), w.by_uid


def _flush_instances(w: _Writer) -> list[str]:
    out: list[str] = []
    for full in w.pending:
        out += w.pending_lines[full]
    w.pending.clear()
    w.pending_lines.clear()
    return out


def _tree_nodes_model(subtrees: _Subtrees, trees: Sequence[tuple[str, Node]],
                      actions: ActionRegistry) -> list[str]:
    """The model: each subtree with its arguments as ports (a tree that is an
    HLB expanded on its own has its arguments as the ports' defaults, so that
    an import declares them), then the nodes."""
    lines = ["  <TreeNodesModel>"]
    tops = {tid: dict(call.args) for tid, root in trees if (call := _call(root)) is not None}
    for sid in [*tops, *(s for s in subtrees.order if s not in tops)]:
        if sid in tops:  # a required parameter's port has no default
            ports = tuple(PortModel(k, _value_type(v), None if isinstance(v, Placeholder)
                                    else port_text(v)) for k, v in tops[sid].items())
        else:
            ports = tuple(PortModel(k, _value_type(v)) for k, v in subtrees.args[sid].items())
        lines += _model_xml(NodeModel("SubTree", sid, ports), "    ")
    for m in node_models([r for _, r in trees], actions=actions):
        lines += _model_xml(m, "    ")
    lines.append("  </TreeNodesModel>")
    return lines


def _value_type(value: Any) -> str:
    if isinstance(value, Placeholder):
        return PORT_TYPES.get(value.kind, "std::string")
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "double"
    return "std::string"


def tree_xml_with_uids(root: Node, tree_id: str = "MainTree", *,
                       actions: ActionRegistry = DEFAULT_ACTIONS) -> tuple[str, list[Node]]:
    """The XML of one tree with BT.CPP's node uids, and the spec node of each
    uid in uid order (``nodes[uid - 1]``).

    This is what a Groot2 server returns for the tree request: every node
    carries ``_uid``, every ``BehaviorTree`` and ``SubTree`` a ``_fullpath``,
    and each subtree *instance* has its own ``BehaviorTree`` (as BT.CPP's
    ``WriteTreeToXML(tree, true, true)`` writes them). Uids are BT.CPP's:
    pre-order from 1 over the tree, a ``SubTree`` node counted just before
    the root of its subtree; so ``nodes`` is ``list(root.walk())`` with the
    root of each expanded HLB (a node whose ``call`` is set, the root
    excepted) listed twice in a row: once for the ``SubTree`` node, once for
    itself. Both report that node's status (a BT.CPP SubTree returns its
    root's status).

    The py_trees tree that :func:`mapfocus.bt.build.build_tree` (or
    :func:`mapfocus.robot.compiler.compile_robot`, for ``robot_spec``)
    builds from the same spec has one behaviour per spec node in the same
    pre-order: ``list(mapfocus.bt.build.walk(py_root))[i]`` is
    ``list(root.walk())[i]``; :func:`uid_positions` gives that index ``i``
    for each uid.

    >>> from mapfocus.lang.treespec import SubtreeCall
    >>> sub = Leaf("W", "action", "wander", call=SubtreeCall("W", {}))
    >>> xml, nodes = tree_xml_with_uids(Composite("top", "selector", (sub,)))
    >>> [n.name for n in nodes], uid_positions(Composite("top", "selector", (sub,)))
    (['top', 'W', 'W'], [0, 1, 1])
    >>> print(xml.split("<TreeNodesModel>")[0])  # doctest: +NORMALIZE_WHITESPACE
    <root BTCPP_format="4" main_tree_to_execute="MainTree">
      <BehaviorTree ID="MainTree" _fullpath="">
        <ReactiveFallback name="top" _uid="1">
          <SubTree ID="W" _fullpath="W::2" _uid="2"/>
        </ReactiveFallback>
      </BehaviorTree>
      <BehaviorTree ID="W" _fullpath="W::2">
        <wander name="W" _uid="3"/>
      </BehaviorTree>
    """
    return _export([(tree_id, root)], main=None, uids=True, model=True, actions=actions)


def uid_positions(root: Node) -> list[int]:
    """For each uid of :func:`tree_xml_with_uids` (``positions[uid - 1]``), the
    index of its node in ``root.walk()`` order, which is also
    :func:`mapfocus.bt.build.walk` order over the built py_trees tree."""
    out: list[int] = []
    counter = [0]

    def visit(node: Node, top: bool) -> None:
        index = counter[0]
        counter[0] += 1
        if _call(node) is not None and not top:
            out.append(index)  # the SubTree node: its root's status
        out.append(index)
        for child in _children(node):
            visit(child, False)

    visit(root, True)
    return out


# -- the port-free copy behaviortreepy ticks ------------------------------------------

#: IDs of the nodes :func:`scripted_copy` writes and a harness registers.
SCRIPTED, OBSERVE, GATE, JOIN, CHILD = ("MFScripted", "MFObserve", "MFGate",
                                        "MFParallelJoin", "MFParallelChild")


@dataclass(frozen=True)
class ScriptedNode:
    """A node of an exported tree as :func:`scripted_copy` numbers it: its
    BT.CPP uid, node ID (a SubTree's: the subtree's ID), ports, whether it is a
    leaf, and ``size``, the number of uids of its subtree (itself included:
    its descendants are uids ``uid + 1 .. uid + size - 1``)."""

    uid: int
    id: str
    ports: Mapping[str, str]
    leaf: bool
    size: int = 1


def scripted_nodes(xml: str) -> list[ScriptedNode]:
    """Every node of the main tree of an exported ``xml``, in uid order
    (BT.CPP's: pre-order, subtrees expanded, SubTree nodes counted)."""
    return [n for n, _ in _numbered(xml)[0]]


def _numbered(xml: str) -> tuple[list[tuple[ScriptedNode, Any]], dict[str, Any], str]:
    import xml.etree.ElementTree as ET

    root = ET.fromstring(xml)
    trees = {t.get("ID", ""): t for t in root.findall("BehaviorTree")}
    main = root.get("main_tree_to_execute") or next(iter(trees))
    out: list[tuple[ScriptedNode, Any]] = []

    def visit(el: Any) -> None:
        ports = {k: v for k, v in el.attrib.items()
                 if k not in ("name", "ID", "_uid", "_fullpath")}
        leaf = el.tag != "SubTree" and len(el) == 0
        at = len(out)
        out.append((ScriptedNode(at + 1, el.get("ID", el.tag) if el.tag == "SubTree"
                                 else el.tag, ports, leaf), el))
        if el.tag == "SubTree":
            visit(trees[el.get("ID", "")][0])
        for child in el:
            visit(child)
        out[at] = (dataclasses.replace(out[at][0], size=len(out) - at), el)

    visit(trees[main][0])
    return out, trees, main


def scripted_copy(xml: str, *, observe: bool = False) -> str:
    """The port-free copy of an exported tree that behaviortreepy can parse and
    tick: BT.CPP rejects XML ports a node does not declare, and nodes
    registered from Python cannot declare any.

    Every node is named by its uid in the export (``name="7"``; uids as
    :func:`tree_xml_with_uids` gives them, so the copy's own uids differ where
    nodes are added) and loses its ports:

    * every leaf (action, condition, guard, idle) is ``<MFScripted/>``: a
      harness registers it as a stateful action answering, per uid and per
      tick, a scripted status;
    * the built-in controls and decorators stay as they are;
    * each subtree *instance* becomes a ``<SubTree ID="ID@uid">`` of its own,
      so that the same HLB called twice has leaves with distinct uids;
    * a custom decorator (``MFRetry``, ``MFTimeout``, ...) keeps its ID, for a
      harness to register as a simple decorator (its parameters are in
      :func:`scripted_nodes`); ``MFOneShot``'s child runs behind
      ``<Fallback><MFGate/>child</Fallback>`` (the gate succeeds once the
      child has succeeded, so the child is never ticked again), since a
      BT.CPP simple decorator always ticks its child;
    * ``MFParallel`` (a control, which Python cannot register) becomes
      ``<MFParallelJoin><Parallel success_count="-1"><MFParallelChild>`` ...:
      each child's wrapper records its child's status and answers RUNNING,
      so BT.CPP's Parallel ticks every child every tick and never decides;
      the join decides as py_trees does, and halts them. With
      ``synchronise``, a child that succeeded sits behind an ``MFGate``.

    With ``observe``, every node that is not a leaf sits in an
    ``<MFObserve name="uid">`` decorator that a harness registers to record
    the status it returns and pass it on unchanged: BT.CPP gives Python no
    other way to see a built-in node's status in each tick.
    """
    numbered, trees, main = _numbered(xml)
    # The copy walks the tree in the order _numbered did (pre-order, a subtree
    # where it is called), so the n-th node met has uid n; a subtree's element
    # is met once per instance, so uids cannot be keyed by element.
    uids = iter(numbered)
    extra: list[str] = []
    n_ids = iter(range(1, 1 << 30))

    def copy(el: Any, pad: str) -> list[str]:
        node, expected = next(uids)
        assert expected is el
        uid = node.uid
        if el.tag == "SubTree":
            sid = f"{el.get('ID')}@{uid}"
            body = trees[el.get("ID", "")][0]
            extra.extend([f"  <BehaviorTree ID={quoteattr(sid)}>", *copy(body, "    "),
                          "  </BehaviorTree>"])
            return _observed([f"{pad}<SubTree ID={quoteattr(sid)} name=\"{uid}\"/>"],
                             uid, pad, observe)
        if node.leaf:
            return [f"{pad}<{SCRIPTED} name=\"{uid}\"/>"]
        kids = list(el)
        if node.id == "MFParallel":
            return _observed(_parallel(uid, node, kids, pad, copy), uid, pad, observe)
        if node.id == "MFOneShot":
            inner = [f"{pad}  <Fallback name=\"aux{next(n_ids)}\">",
                     f"{pad}    <{GATE} name=\"gate:{uid}\"/>",
                     *[line for k in kids for line in copy(k, pad + "    ")],
                     f"{pad}  </Fallback>"]
        else:
            inner = [line for k in kids for line in copy(k, pad + "  ")]
        lines = [f"{pad}<{node.id} name=\"{uid}\">", *inner, f"{pad}</{node.id}>"]
        return _observed(lines, uid, pad, observe)

    def _parallel(uid: int, node: ScriptedNode, kids: list[Any], pad: str,
                  copy_: Any) -> list[str]:
        lines = [f"{pad}<{JOIN} name=\"{uid}\">",
                 f"{pad}  <Parallel name=\"aux{next(n_ids)}\" success_count=\"-1\" "
                 "failure_count=\"1\">"]
        sync = node.ports.get("synchronise") == "true" and \
            node.ports.get("policy") == "success_on_all"
        for i, k in enumerate(kids):
            lines.append(f"{pad}    <{CHILD} name=\"child:{uid}:{i}\">")
            body = copy_(k, pad + ("        " if sync else "      "))
            if sync:
                lines += [f"{pad}      <Fallback name=\"aux{next(n_ids)}\">",
                          f"{pad}        <{GATE} name=\"gate:{uid}:{i}\"/>", *body,
                          f"{pad}      </Fallback>"]
            else:
                lines += body
            lines.append(f"{pad}    </{CHILD}>")
        lines += [f"{pad}  </Parallel>", f"{pad}</{JOIN}>"]
        return lines

    body = copy(trees[main][0], "    ")
    out = [f"<root BTCPP_format=\"4\" main_tree_to_execute={quoteattr(main)}>",
           f"  <BehaviorTree ID={quoteattr(main)}>", *body, "  </BehaviorTree>", *extra,
           "</root>"]
    return "\n".join(out)


def _observed(lines: list[str], uid: int, pad: str, observe: bool) -> list[str]:
    if not observe:
        return lines
    return [f"{pad}<{OBSERVE} name=\"{uid}\">", *["  " + line for line in lines],
            f"{pad}</{OBSERVE}>"]


# -- behaviour files, the model check, import --------------------------------------------


def behaviour_trees(behaviours: BehaviourSet, name: str | None = None, *,
                    path: str = "<behaviours>",
                    actions: ActionRegistry = DEFAULT_ACTIONS) -> list[tuple[str, Node]]:
    """The trees a behaviour file exports: for each CB, one tree per role
    (``CB@role``, what a robot in that role runs), then each HLB on its own
    (with its parameters' defaults); or only behaviour ``name``'s.

    Raises :class:`~mapfocus.errors.ConfigError` for an unknown ``name`` (with
    the behaviour meant) or a behaviour that does not expand.
    """
    sink = Diagnostics()
    defs = behaviours.defs
    if name is not None and name not in defs:
        sink.error(Mark(path), "unknown-behaviour", f"--behaviour {name}: no behaviour "
                   f"'{name}' in {path}", hint=did_you_mean(name, defs) or
                   ("its behaviours: " + ", ".join(defs) if defs else "it declares none"))
        raise ConfigError(sink.sorted())
    expander = Expander(behaviours, sink, actions=actions)
    chosen = [name] if name is not None else \
        [n for n, d in defs.items() if d.layer == "cb"] + \
        [n for n, d in defs.items() if d.layer == "hlb"]
    out: list[tuple[str, Node]] = []
    for n in chosen:
        d = defs[n]
        if d.layer == "cb":
            out += [(f"{n}@{role}", t) for role in d.roles
                    if (t := expander.role_spec(d, role)) is not None]
        else:
            tree = expander.expand(n, placeholders=True)
            if tree is not None:
                out.append((n, tree))
    if sink.has_errors:
        raise ConfigError(sink.sorted())
    if not out:
        sink.error(Mark(path), "nothing-to-export", f"{path} declares no HLB or CB: no tree "
                   "to export", hint="export an LLB with --behaviour NAME, or a rule file "
                   "with a selector (a robot's whole tree)")
        raise ConfigError(sink.sorted())
    return out


#: The BT.CPP built-ins that need no model, with their element kind.
_BUILTIN_KINDS = {m.id: m.element for m in _BUILTINS.values()}


def check_model(xml: str) -> list[str]:
    """Problems of an exported document against its own ``<TreeNodesModel>``
    (empty when none): every node used is a BT.CPP built-in or declared
    there, as the right kind (a control has children, a decorator one, a leaf
    none), with only declared ports, every port without a default given, and
    every value of its declared type (bool, int, double, json; ``{key}``
    blackboard references are accepted anywhere); every SubTree names a
    BehaviorTree. This is the schema check an XSD would do, had BT.CPP one.
    """
    import xml.etree.ElementTree as ET

    root = ET.fromstring(xml)
    problems: list[str] = []
    if root.tag != "root" or root.get("BTCPP_format") != "4":
        problems.append("the document is not <root BTCPP_format=\"4\">")
    trees = {t.get("ID", ""): t for t in root.iter("BehaviorTree")}
    if root.get("main_tree_to_execute") not in trees:
        problems.append(f"main_tree_to_execute={root.get('main_tree_to_execute')!r} "
                        "names no BehaviorTree")
    models: dict[str, Any] = {}
    for model in root.iter("TreeNodesModel"):
        for m in model:
            models[m.get("ID", "")] = m
    for tid, tree in trees.items():
        if len(tree) != 1:
            problems.append(f"BehaviorTree {tid!r} has {len(tree)} root nodes, not 1")
        for el in tree.iter():
            if el is not tree:
                problems += _check_element(el, models, trees)
    return problems


_CHECKED_TYPES: Mapping[str, Any] = {
    "bool": lambda v: v in ("true", "false"), "int": lambda v: re.fullmatch(r"-?\d+", v),
    "double": lambda v: _is_float(v), "json": lambda v: _is_json(v),
}


def _check_element(el: Any, models: Mapping[str, Any], trees: Mapping[str, Any]) -> list[str]:
    where = f"<{el.tag} name={el.get('name')!r}>"
    if el.tag == "SubTree":
        if el.get("ID") not in trees:
            return [f"{where}: SubTree {el.get('ID')!r} names no BehaviorTree"]
        element = "SubTree"
        model = models.get(el.get("ID", ""))
    elif el.tag in _BUILTIN_KINDS:
        element, model = _BUILTIN_KINDS[el.tag], None
    elif el.tag in models:
        model = models[el.tag]
        element = model.tag
    else:
        return [f"{where}: node {el.tag!r} is neither a BT.CPP built-in nor declared"]
    problems = []
    arity = {"Control": len(el) >= 1, "Decorator": len(el) == 1, "Action": len(el) == 0,
             "Condition": len(el) == 0, "SubTree": len(el) == 0}
    if not arity.get(element, False):
        problems.append(f"{where}: a {element} with {len(el)} children")
    ports = {p.get("name"): p for p in (model if model is not None else ())}
    for key, value in el.attrib.items():
        if key in ("name", "_uid", "_fullpath") or (key == "ID" and el.tag == "SubTree"):
            continue
        port = ports.get(key)
        if port is None:
            problems.append(f"{where}: port {key!r} is not declared")
            continue
        check = _CHECKED_TYPES.get(port.get("type", ""))
        if check is not None and not value.startswith("{") and not check(value):
            problems.append(f"{where}: port {key}={value!r} is not a {port.get('type')}")
    for pname, port in ports.items():
        if port.get("default") is None and pname not in el.attrib:
            problems.append(f"{where}: port {pname!r} has no default and is not given")
    return problems


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _is_json(text: str) -> bool:
    try:
        json.loads(text)
    except ValueError:
        return False
    return True


def import_xml(text: str, path: str = "<xml>", *, imports: Sequence[str] = (),
               actions: ActionRegistry = DEFAULT_ACTIONS) -> str:
    """The behaviour file (YAML text) of a BT.CPP format-4 document: see
    :mod:`mapfocus.bt.btcpp_import`."""
    from mapfocus.bt import btcpp_import

    return btcpp_import.import_xml(text, path, imports=imports, actions=actions)
