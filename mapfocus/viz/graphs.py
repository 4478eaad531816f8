"""Graphs of a robot's rules: behaviours, the Selector's automaton, behaviour trees.

Three plain functions turn the checked documents into networkx graphs that
any tool can read; this module computes data only (:mod:`mapfocus.viz.graphdraw`
makes pictures of it):

* :func:`behaviour_graph` -- the three layers of section 3.4 (Fig. 2): a node
  per LLB, HLB and CB, an edge from each behaviour to every behaviour it
  uses; the edges of a CB say which ``role`` uses the target.
* :func:`fsa_graph` -- the Selector (section 4.3): a node per state with its
  priority list of behaviours, an edge per transition labelled with its
  condition.
* :func:`tree_graph` -- one expanded :mod:`mapfocus.lang.treespec` tree, children in
  order.

Every graph says what it is in ``graph.graph["kind"]`` (``"behaviours"``,
``"fsa"`` or ``"tree"``). Three writers serialise any of them:
:func:`to_json` (node-link data, keys in a stable order), :func:`write_graphml`
(attributes made GraphML-safe by :func:`graphml_safe`) and :func:`to_dot` /
:func:`write_dot` (Graphviz DOT text, written by hand: no Graphviz needed).

>>> from mapfocus.lang.treespec import Composite, Leaf
>>> g = tree_graph(Composite("GET-ITEM", "sequence", memory=True, children=(
...     Leaf("GoToItem", "action", "move_to_nearest"), Leaf("CatchItem", "action", "catch_item"))))
>>> [(g.nodes[v]["label"], d["order"]) for _, v, d in g.out_edges("0", data=True)]
[('GoToItem', 0), ('CatchItem', 1)]
>>> to_json(g)["nodes"][0]  # doctest: +NORMALIZE_WHITESPACE
{'id': '0', 'category': 'composite', 'depth': 0, 'kind': 'sequence', 'label': 'GET-ITEM',
 'memory': True}
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import networkx as nx

from mapfocus.diagnostics import Mark
from mapfocus.lang import treespec as spec
from mapfocus.lang.behaviourfiles import BehaviourDef, BehaviourSet
from mapfocus.lang.protocolspec import ProtocolDef, Transition
from mapfocus.lang.selector import SelectorSpec, State

__all__ = [
    "COMPOSITE_SYMBOLS",
    "DATA_WRITERS",
    "behaviour_graph",
    "fsa_graph",
    "graphml_safe",
    "protocol_graph",
    "shorten",
    "to_dot",
    "to_json",
    "tree_graph",
    "write_dot",
    "write_graphml",
    "write_json",
]

#: py_trees-like symbols of the composites, used in tree labels.
COMPOSITE_SYMBOLS: Mapping[str, str] = {"sequence": "→", "selector": "?", "parallel": "⇉"}

#: Prefix of the data attributes in DOT, so they never clash with Graphviz's
#: own attributes (``layer``, ``root``, ...).
DOT_DATA_PREFIX = "mf_"


def shorten(text: str, limit: int = 40) -> str:
    """``text`` on one line, cut with an ellipsis past ``limit`` characters.

    >>> shorten("any robot where distance < 0.3 and behaviour == 'LEAD-HOME'")
    'any robot where distance < 0.3 and beha…'
    >>> shorten("me.holding  ==\\n none")
    'me.holding == none'
    """
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 1] + "…"


# -- behaviours ---------------------------------------------------------------------------
def behaviour_graph(behaviours: BehaviourSet) -> nx.DiGraph:
    """The three-layer behaviour set as a graph: who uses whom.

    Nodes are behaviour names with ``layer`` (``llb``, ``hlb`` or ``cb``),
    ``label``, ``doc``, ``file`` and ``line`` (where it is defined). An edge
    ``u -> v`` (``kind="uses"``) means that ``u``'s tree or one of its roles
    refers to ``v``; references to undefined names are left out (the checker
    reports them). Edges from a CB carry the ``role`` that runs the target
    (roles joined with ``", "`` when several do).

    >>> from mapfocus.lang.rules import load_rules_text
    >>> rules = load_rules_text('''
    ... version: 1
    ... kind: behaviours
    ... llb:
    ...   CatchItem: {action: catch_item}
    ...   Stop: {action: stop}
    ... hlb:
    ...   GET-ITEM:
    ...     tree: {sequence: {memory: true, children: [Stop, CatchItem]}}
    ... ''')
    >>> g = behaviour_graph(rules.behaviours)
    >>> sorted(g.edges(data="kind"))
    [('GET-ITEM', 'CatchItem', 'uses'), ('GET-ITEM', 'Stop', 'uses')]
    >>> g.nodes["GET-ITEM"]["layer"], g.nodes["GET-ITEM"]["line"]
    ('hlb', 8)
    """
    g = nx.DiGraph(kind="behaviours")
    for d in behaviours.defs.values():
        g.add_node(d.name, **_behaviour_attrs(d))
    for d in behaviours.defs.values():
        for order, (target, roles) in enumerate(_uses_with_roles(d).items()):
            if target in behaviours.defs:
                attrs: dict[str, Any] = {"kind": "uses", "order": order}
                if roles:
                    attrs["role"] = ", ".join(roles)
                g.add_edge(d.name, target, **attrs)
    return g


def _behaviour_attrs(d: BehaviourDef) -> dict[str, Any]:
    attrs: dict[str, Any] = {"layer": d.layer, "label": d.name, "doc": d.doc, **_where(d.mark)}
    if d.action is not None:
        attrs["action"] = d.action
    if d.roles:
        attrs["roles"] = list(d.roles)
    return attrs


def _uses_with_roles(d: BehaviourDef) -> dict[str, list[str]]:
    """What ``d`` uses, in order, each with the roles (of a CB) that use it."""
    out: dict[str, list[str]] = {name: [] for name in d.uses()}
    for role in d.roles:
        # uses() of a copy holding one role tells what that role runs.
        for name in dataclasses.replace(d, tree=None, roles={role: d.roles[role]}).uses():
            out.setdefault(name, []).append(role)
    return out


def _where(mark: Mark | None) -> dict[str, Any]:
    return {} if mark is None else {"file": mark.path, "line": mark.line}


# -- the Selector's automaton ---------------------------------------------------------------
def fsa_graph(selector: SelectorSpec) -> nx.MultiDiGraph:
    """The Selector's automaton: states, and transitions labelled with conditions.

    A state node has ``label``, ``initial`` and ``final`` (bools), and its
    priority list of rules, first to last: ``behaviours`` (``RUN`` or
    ``RUN@role``) and, index for index, ``guards`` (the ``when`` as written,
    ``""`` for *always*). An edge per transition has ``label`` and
    ``condition`` (the ``when`` as written), ``expression`` (the compiled
    text) and ``order`` (transitions are tried in this order). The graph's
    ``initial`` attribute names the initial state.

    >>> from types import SimpleNamespace
    >>> from mapfocus.lang.selector import Guard, Rule, Transition
    >>> m = Mark("rules.yaml", 3)
    >>> holding = Guard("holding", SimpleNamespace(text="me.holding != none"), m)
    >>> states = {
    ...     "searching": State("searching", m, [Rule(None, "GET-ITEM", None, m)],
    ...                        [Transition(holding, "carrying", m)]),
    ...     "carrying": State("carrying", m, [Rule(None, "HOME", "leader", m)], final=True),
    ... }
    >>> g = fsa_graph(SelectorSpec("searching", states, m))
    >>> g.graph["initial"], g.nodes["carrying"]["behaviours"]
    ('searching', ['HOME@leader'])
    >>> [(u, v, d["label"]) for u, v, d in g.edges(data=True)]
    [('searching', 'carrying', 'holding')]
    """
    g = nx.MultiDiGraph(kind="fsa", initial=selector.initial)
    for s in selector.states.values():
        g.add_node(s.name, **_state_attrs(s, initial=s.name == selector.initial))
    for s in selector.states.values():
        for order, t in enumerate(s.transitions):
            if t.to in selector.states:
                g.add_edge(s.name, t.to, label=t.when.label, condition=t.when.label,
                           expression=str(getattr(t.when.condition, "text", t.when.label)),
                           order=order, **_where(t.mark))
    return g


def protocol_graph(protocol: ProtocolDef, role: str) -> nx.MultiDiGraph:
    """One role of a protocol as an automaton, drawn like the Selector's FSA.

    A state node lists its transitions, in the order they are tried (the
    role's ``any:`` ones last): ``behaviours`` holds each one's trigger and
    where it goes (``after $call_timeout -> calling``), ``guards`` its guard.
    An edge per transition that changes state (``goto``) has ``label`` (the
    trigger) and ``order``; ``final`` marks a state that ``aborts`` the CB.

    >>> from mapfocus.lang.rules import load_rules
    >>> p = load_rules("behaviours/recruit.yaml").behaviours.protocols["recruit"]
    >>> g = protocol_graph(p, "caller")
    >>> g.graph["initial"], sorted(g.nodes)
    ('idle', ['backoff', 'calling', 'confirmed', 'idle'])
    >>> g.nodes["calling"]["behaviours"][0]
    'after $answer_window (award) -> confirmed'
    """
    spec_ = protocol.roles[role]
    g = nx.MultiDiGraph(kind="fsa", initial=spec_.initial, protocol=protocol.name, role=role)
    for st in spec_.states.values():
        ts = _effective(st.on, spec_.any)
        g.add_node(st.name, label=st.name, initial=st.name == spec_.initial, final=st.aborts,
                   behaviours=[_trigger(t) + (f" -> {t.goto}" if t.goto else "") for t in ts],
                   guards=["" if t.guard is None else t.guard.text for t in ts],
                   partner=st.partner, **_where(st.mark))
    for st in spec_.states.values():
        for order, t in enumerate(_effective(st.on, spec_.any)):
            if t.goto is not None and t.goto in spec_.states and t.goto != st.name:
                g.add_edge(st.name, t.goto, label=shorten(_trigger(t), 30),
                           condition="" if t.guard is None else t.guard.text, order=order,
                           **_where(t.mark))
    return g


def _effective(own: list[Transition], anywhere: list[Transition]) -> list[Transition]:
    """A state's transitions, then the role's ``any:`` ones it does not shadow
    (an input its own unguarded transition takes first)."""
    taken = {t.name for t in own if t.trigger == "input" and t.guard is None}
    return [*own, *(t for t in anywhere if not (t.trigger == "input" and t.name in taken))]


def _trigger(t: Transition) -> str:
    """A transition's trigger as written: ``message confirm``, ``after $x``, ..."""
    def time(value: float | str | None) -> str:
        return f"${value}" if isinstance(value, str) else f"{value:g}" if value is not None \
            else ""

    if t.trigger == "input":
        text = f"input {t.name}"
    elif t.trigger == "message":
        text = "message " + "|".join(t.kinds) + ("" if t.sender == "any" else f" from {t.sender}")
    elif t.trigger == "when":
        text = "when"
    else:
        text = f"{t.trigger} {time(t.time)}"
    if t.awards:
        text += " (award)"
    return text


def _state_attrs(s: State, *, initial: bool) -> dict[str, Any]:
    return {
        "label": s.name,
        "initial": initial,
        "final": s.final,
        "behaviours": [r.run if r.role is None else f"{r.run}@{r.role}" for r in s.rules],
        "guards": ["" if r.when is None else r.when.label for r in s.rules],
        **_where(s.mark),
    }


# -- behaviour trees -------------------------------------------------------------------------
def tree_graph(spec_root: spec.Node) -> nx.DiGraph:
    """A tree spec as a graph; node ids are child paths (``"0"``, ``"0.1"``, ...).

    Every node has ``label`` (the spec's name), ``depth``, ``kind``
    (``sequence``, ``selector``, ``parallel``, a decorator kind such as
    ``retry``, ``action`` or ``condition``) and ``category`` (``composite``,
    ``decorator``, ``action`` or ``condition``). Sequences and selectors add
    ``memory``; parallels ``policy`` and ``synchronise``; decorators with a
    parameter ``param``; leaves ``key`` (the primitive or the expression) and
    ``params``. Edges go from parent to child with ``order`` (0 first).

    >>> from mapfocus.lang.treespec import Decorator, Leaf
    >>> g = tree_graph(Decorator("retry", "retry", Leaf("catch", "action", "catch_item"), 3))
    >>> g.nodes["0"]["param"], g.nodes["0.0"]["kind"], g.graph["root"]
    (3, 'action', '0')
    """
    g = nx.DiGraph(kind="tree", root="0")
    _add_tree_node(g, spec_root, "0", 0)
    return g


def _add_tree_node(g: nx.DiGraph, node: spec.Node, node_id: str, depth: int) -> None:
    g.add_node(node_id, label=node.name, depth=depth, **_tree_attrs(node))
    for order, child in enumerate(_children(node)):
        child_id = f"{node_id}.{order}"
        _add_tree_node(g, child, child_id, depth + 1)
        g.add_edge(node_id, child_id, order=order)


def _children(node: spec.Node) -> tuple[spec.Node, ...]:
    if isinstance(node, spec.Composite):
        return node.children
    if isinstance(node, spec.Decorator):
        return (node.child,)
    return ()


def _tree_attrs(node: spec.Node) -> dict[str, Any]:
    if isinstance(node, spec.Composite):
        extra: dict[str, Any] = ({"policy": node.policy, "synchronise": node.synchronise}
                                 if node.kind == "parallel" else {"memory": node.memory})
        return {"kind": node.kind, "category": "composite", **extra, **_where(node.mark)}
    if isinstance(node, spec.Decorator):
        param = {} if node.param is None else {"param": node.param}
        return {"kind": node.kind, "category": "decorator", **param, **_where(node.mark)}
    if isinstance(node, spec.Leaf):
        return {"kind": node.kind, "category": node.kind, "key": node.key,
                "params": dict(node.params), **_where(node.mark)}
    return {"kind": "unknown", "category": "unknown"}


# -- JSON ------------------------------------------------------------------------------------
def to_json(graph: nx.Graph) -> dict[str, Any]:
    """Node-link data of ``graph``, JSON-ready, with keys in a stable order.

    Read it back with ``nx.node_link_graph(data, edges="edges")``. Each node
    is ``{"id": ..., <attributes sorted by name>}``, each edge ``{"source",
    "target"[, "key"], <attributes sorted>}``; tuples become lists, mappings
    get sorted string keys and anything else that JSON cannot hold becomes
    its ``str``.

    >>> g = nx.DiGraph(kind="demo")
    >>> g.add_edge("a", "b", weight=2, label="ab")
    >>> to_json(g)["edges"]
    [{'source': 'a', 'target': 'b', 'label': 'ab', 'weight': 2}]
    """
    multi = graph.is_multigraph()
    edges: Iterable[tuple[Any, ...]] = (graph.edges(keys=True, data=True) if multi
                                        else graph.edges(data=True))
    return {
        "directed": graph.is_directed(),
        "multigraph": multi,
        "graph": _json_value(dict(graph.graph)),
        "nodes": [{"id": _json_value(n), **_json_value(a)} for n, a in graph.nodes(data=True)],
        "edges": [_json_edge(e, multi) for e in edges],
    }


def _json_edge(edge: tuple[Any, ...], multi: bool) -> dict[str, Any]:
    head: dict[str, Any] = {"source": _json_value(edge[0]), "target": _json_value(edge[1])}
    if multi:
        head["key"] = _json_value(edge[2])
    return {**head, **_json_value(edge[-1])}


def _json_value(value: Any) -> Any:
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, Mapping):
        return {str(k): _json_value(value[k]) for k in sorted(value, key=str)}
    if isinstance(value, list | tuple | set | frozenset):
        items = sorted(value, key=str) if isinstance(value, set | frozenset) else value
        return [_json_value(v) for v in items]
    return str(value)


def write_json(graph: nx.Graph, path: str | os.PathLike[str]) -> None:
    """Write :func:`to_json` of ``graph`` to ``path`` (UTF-8, indented)."""
    with open(path, "w", encoding="utf-8") as f:
        json.dump(to_json(graph), f, indent=2, ensure_ascii=False)
        f.write("\n")


# -- GraphML ---------------------------------------------------------------------------------
_GRAPHML_TYPES = (bool, int, float, str)


def graphml_safe(graph: nx.Graph) -> nx.Graph:
    """A copy of ``graph`` whose attributes GraphML can hold: str, int, float, bool.

    ``None`` values are dropped; lists and mappings become JSON text; an
    attribute whose values differ in type between elements (``3`` here,
    ``2.5`` there) becomes text everywhere, because GraphML declares one type
    per attribute name.

    >>> g = nx.DiGraph()
    >>> g.add_node("a", roles=["leader", "supporter"], param=3, doc=None)
    >>> g.add_node("b", param=2.5)
    >>> safe = graphml_safe(g)
    >>> safe.nodes["a"], safe.nodes["b"]
    ({'roles': '["leader", "supporter"]', 'param': '3'}, {'param': '2.5'})
    """
    safe = graph.copy()
    safe.graph = _safe_attrs([safe.graph])[0]
    _replace_all([a for _, a in safe.nodes(data=True)])
    _replace_all([e[-1] for e in safe.edges(data=True)])
    return safe


def _replace_all(dicts: list[dict[str, Any]]) -> None:
    for old, new in zip(dicts, _safe_attrs(dicts), strict=True):
        old.clear()
        old.update(new)


def _safe_attrs(dicts: list[dict[str, Any]]) -> list[dict[str, Any]]:
    converted = [{k: _scalar(v) for k, v in d.items() if v is not None} for d in dicts]
    kinds: dict[str, set[type]] = {}
    for d in converted:
        for k, v in d.items():
            kinds.setdefault(k, set()).add(type(v))
    mixed = {k for k, ts in kinds.items() if len(ts) > 1}
    return [{k: str(v) if k in mixed else v for k, v in d.items()} for d in converted]


def _scalar(value: Any) -> bool | int | float | str:
    if type(value) in _GRAPHML_TYPES:
        return value  # type: ignore[no-any-return]
    return json.dumps(_json_value(value), ensure_ascii=False)


def write_graphml(graph: nx.Graph, path: str | os.PathLike[str]) -> None:
    """Write ``graph`` as GraphML (after :func:`graphml_safe`)."""
    nx.write_graphml(graphml_safe(graph), os.fspath(path))


# -- DOT ---------------------------------------------------------------------------------------
_DOT_GRAPH = {
    "behaviours": {"rankdir": "LR", "nodesep": "0.25", "ranksep": "1.2"},
    "fsa": {"rankdir": "TB"},
    "tree": {"rankdir": "TB", "ordering": "out"},
}
_DOT_NODE_STYLE = {
    "hlb": {"shape": "box", "style": "rounded,filled", "fillcolor": "#dbe9f6"},
    "cb": {"shape": "box", "style": "filled,bold", "fillcolor": "#fde3c4", "peripheries": "2"},
    "llb": {"shape": "box", "style": "filled", "fillcolor": "#e6efdc"},
    "state": {"shape": "box", "style": "rounded,filled", "fillcolor": "#f3f3f3"},
    "sequence": {"shape": "box", "style": "filled", "fillcolor": "orange"},
    "selector": {"shape": "octagon", "style": "filled", "fillcolor": "cyan"},
    "parallel": {"shape": "parallelogram", "style": "filled", "fillcolor": "gold"},
    "decorator": {"shape": "ellipse", "style": "filled", "fillcolor": "ghostwhite"},
    "action": {"shape": "ellipse", "style": "filled", "fillcolor": "gray"},
    "condition": {"shape": "ellipse", "style": "filled", "fillcolor": "lightgoldenrod1"},
}


def to_dot(graph: nx.Graph, *, name: str | None = None) -> str:
    """Graphviz DOT text for ``graph``, styled by ``graph.graph["kind"]``.

    Presentation attributes (``label``, ``shape``, ``style``, ...) are
    Graphviz's; every data attribute is kept too, named with the prefix
    ``mf_`` so that none clashes with a Graphviz attribute. A behaviour graph
    puts HLBs in the first rank and LLBs in the last, as in Fig. 2; an
    automaton gets an arrow from a start point into its initial state.

    >>> g = nx.DiGraph(kind="behaviours")
    >>> g.add_node("GET-ITEM", layer="hlb", label="GET-ITEM")
    >>> g.add_node("Stop", layer="llb", label="Stop")
    >>> g.add_edge("GET-ITEM", "Stop", kind="uses")
    >>> print(to_dot(g), end="")  # doctest: +ELLIPSIS
    digraph "behaviours" {
      graph [rankdir="LR", nodesep="0.25", ranksep="1.2", mf_kind="behaviours"];
      node [fontname="Helvetica", fontsize="10"];
      edge [fontname="Helvetica", fontsize="9"];
      "GET-ITEM" [label="GET-ITEM", shape="box", ..., mf_layer="hlb"];
      "Stop" [label="Stop", shape="box", ..., mf_layer="llb"];
      { rank="min"; "GET-ITEM"; }
      { rank="max"; "Stop"; }
      "GET-ITEM" -> "Stop" [mf_kind="uses"];
    }
    """
    kind = str(graph.graph.get("kind", ""))
    arrow = "->" if graph.is_directed() else "--"
    lines = [f"{'digraph' if graph.is_directed() else 'graph'} {_q(name or kind or 'G')} {{"]
    lines.append(f"  graph [{_dot_attrs({**_DOT_GRAPH.get(kind, {}), **_data(graph.graph)})}];")
    lines.append('  node [fontname="Helvetica", fontsize="10"];')
    lines.append('  edge [fontname="Helvetica", fontsize="9"];')
    for n, attrs in graph.nodes(data=True):
        lines.append(f"  {_q(n)} [{_dot_attrs(_dot_node(kind, attrs))}];")
    lines.extend(_dot_extras(graph, kind, arrow))
    for u, v, attrs in graph.edges(data=True):
        lines.append(f"  {_q(u)} {arrow} {_q(v)} [{_dot_attrs(_dot_edge(kind, attrs))}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _dot_node(kind: str, attrs: Mapping[str, Any]) -> dict[str, Any]:
    label = str(attrs.get("label", ""))
    if kind == "behaviours":
        style = _DOT_NODE_STYLE.get(str(attrs.get("layer")), {})
    elif kind == "fsa":
        rules = [f"{i}. {b}" for i, b in enumerate(attrs.get("behaviours", []), 1)]
        label = "\n".join([label, *rules])
        style = {**_DOT_NODE_STYLE["state"], **({"peripheries": "2"} if attrs.get("final")
                                                 else {})}
    elif kind == "tree":
        symbol = COMPOSITE_SYMBOLS.get(str(attrs.get("kind")))
        label = f"{symbol} {label}" if symbol else label
        style = _DOT_NODE_STYLE.get(str(attrs.get("category")), {})
        style = _DOT_NODE_STYLE.get(str(attrs.get("kind")), style)
    else:
        style = {}
    return {"label": label, **style, **_data(attrs)}


def _dot_edge(kind: str, attrs: Mapping[str, Any]) -> dict[str, Any]:
    shown = attrs.get("role") if kind == "behaviours" else attrs.get("label")
    return {**({"label": shorten(str(shown))} if shown else {}), **_data(attrs)}


def _dot_extras(graph: nx.Graph, kind: str, arrow: str) -> list[str]:
    """Ranks of a behaviour graph; the start arrow of an automaton."""
    if kind == "behaviours":
        out = []
        for layer, rank in (("hlb", "min"), ("llb", "max")):
            names = [n for n, a in graph.nodes(data=True) if a.get("layer") == layer]
            if names:
                out.append(f"  {{ rank={_q(rank)}; {' '.join(_q(n) + ';' for n in names)} }}")
        return out
    if kind == "fsa" and graph.graph.get("initial") in graph:
        start = _q("__start__")
        return [f'  {start} [shape="point", label=""];',
                f"  {start} {arrow} {_q(graph.graph['initial'])};"]
    return []


def _data(attrs: Mapping[str, Any]) -> dict[str, Any]:
    return {f"{DOT_DATA_PREFIX}{k}": v for k, v in attrs.items()
            if k != "label" and v is not None}


def _dot_attrs(attrs: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={_q(_dot_text(v))}" for k, v in attrs.items())


def _dot_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float | str):
        return str(value)
    return json.dumps(_json_value(value), ensure_ascii=False)


def _q(value: Any) -> str:
    """A DOT quoted string: backslashes and quotes escaped, newlines as ``\\n``."""
    text = str(value).replace("\\", "\\\\").replace('"', '\\"')
    return '"' + text.replace("\r", "").replace("\n", "\\n") + '"'


def write_dot(graph: nx.Graph, path: str | os.PathLike[str]) -> None:
    """Write :func:`to_dot` of ``graph`` to ``path`` (UTF-8)."""
    with open(path, "w", encoding="utf-8") as f:
        f.write(to_dot(graph))


DATA_WRITERS: dict[str, Callable[[nx.Graph, str | os.PathLike[str]], None]] = {
    ".dot": write_dot, ".graphml": write_graphml, ".json": write_json}
"""The graph-as-data formats, by file suffix: written without matplotlib."""

