"""Graphs of behaviours, the Selector and behaviour trees, and their pictures.

The documents are the cooperative foraging case study of the paper
(``tests/data/graphs``): 15 LLBs, 3 HLBs, the CB HOMING-WITH-PUCK with a
leader and a supporter, and a Selector of four states.
"""

from __future__ import annotations

import itertools
import json
import warnings
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import networkx as nx
import pytest
from matplotlib.figure import Figure
from matplotlib.text import Text

from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.errors import MapFocusError
from mapfocus.lang import treespec as spec
from mapfocus.lang.behaviourfiles import Expander
from mapfocus.lang.rules import RuleSet, load_rules, load_rules_text
from mapfocus.lang.selector import Guard, Rule, SelectorSpec, State, Transition
from mapfocus.viz import graphdraw as draw
from mapfocus.viz import graphs

DATA = Path(__file__).parent / "data" / "graphs"
RULES = DATA / "foraging-rules.yaml"
BEHAVIOURS = DATA / "foraging-behaviours.yaml"


@pytest.fixture(scope="module")
def rules() -> RuleSet:
    return load_rules(RULES)


@pytest.fixture(scope="module")
def behaviour_g(rules: RuleSet) -> nx.DiGraph:
    return graphs.behaviour_graph(rules.behaviours)


@pytest.fixture(scope="module")
def fsa_g(rules: RuleSet) -> nx.MultiDiGraph:
    assert rules.selector is not None
    return graphs.fsa_graph(rules.selector)


@pytest.fixture(scope="module")
def tree_spec(rules: RuleSet) -> spec.Node:
    sink = Diagnostics()
    built = Expander(rules.behaviours, sink).expand("LEAD-HOME")
    assert built is not None and not sink.items
    return built


@pytest.fixture(scope="module")
def role_spec(rules: RuleSet) -> spec.Node:
    expander = Expander(rules.behaviours, Diagnostics())
    built = expander.role_spec(rules.behaviours.defs["HOMING-WITH-PUCK"], "supporter")
    assert built is not None
    return built


@pytest.fixture(scope="module")
def tree_g(tree_spec: spec.Node) -> nx.DiGraph:
    return graphs.tree_graph(tree_spec)


def _all(behaviour_g: nx.DiGraph, fsa_g: nx.MultiDiGraph,
         tree_g: nx.DiGraph) -> list[tuple[str, nx.Graph]]:
    return [("behaviours", behaviour_g), ("fsa", fsa_g), ("tree", tree_g)]


# -- the documents ------------------------------------------------------------------------
def test_the_documents_are_a_realistic_case_study(rules: RuleSet) -> None:
    alone = load_rules(BEHAVIOURS)
    layers = [d.layer for d in alone.behaviours.defs.values()]
    assert layers.count("llb") >= 12 and 2 <= layers.count("hlb") <= 3
    (cb,) = [d for d in alone.behaviours.defs.values() if d.layer == "cb"]
    assert len(cb.roles) == 2
    assert rules.selector is not None and 3 <= len(rules.selector.states) <= 4


# -- behaviour_graph -------------------------------------------------------------------------
def test_behaviour_nodes_carry_layer_label_doc_and_where(behaviour_g: nx.DiGraph) -> None:
    node = behaviour_g.nodes["GET-ITEM"]
    assert node["layer"] == "hlb" and node["label"] == "GET-ITEM"
    assert node["doc"] == "reach the nearest item and catch it"
    assert node["file"].endswith("foraging-behaviours.yaml") and node["line"] > 1
    assert behaviour_g.nodes["GoToItem"]["action"] == "move_to_nearest"
    assert behaviour_g.graph["kind"] == "behaviours"


def test_behaviour_edges_are_the_uses_of_each_definition(rules: RuleSet,
                                                         behaviour_g: nx.DiGraph) -> None:
    defs = rules.behaviours.defs
    expected = {(d.name, u) for d in defs.values() for u in d.uses() if u in defs}
    assert set(behaviour_g.edges) == expected
    assert {k for _, _, k in behaviour_g.edges(data="kind")} == {"uses"}


def test_cb_edges_are_labelled_with_their_role(behaviour_g: nx.DiGraph) -> None:
    roles = {v: r for _, v, r in behaviour_g.out_edges("HOMING-WITH-PUCK", data="role")}
    assert roles == {"LEAD-HOME": "leader", "AnswerYes": "supporter", "GoToRobot": "supporter",
                     "ApproachMate": "supporter", "FollowMate": "supporter"}
    assert all(r is None for u, _, r in behaviour_g.edges(data="role")
               if u != "HOMING-WITH-PUCK")


def test_references_that_are_not_behaviours_make_no_edges() -> None:
    # A composite's 'name' is a label, not a reference.
    rules = load_rules_text("""
version: 1
kind: behaviours
llb:
  Stop: {action: stop}
hlb:
  HALT:
    tree: {sequence: {name: halting, memory: true, children: [Stop]}}
""")
    g = graphs.behaviour_graph(rules.behaviours)
    assert rules.behaviours.defs["HALT"].uses() == ["Stop"]
    assert list(g.edges) == [("HALT", "Stop")] and set(g) == {"HALT", "Stop"}


def test_two_roles_running_one_behaviour_share_the_edge() -> None:
    rules = load_rules_text("""
version: 1
kind: behaviours
llb:
  Stop: {action: stop}
protocols:
  duo:
    conversation: call
    roles:
      a: {initial: s, states: {s: {transitions: [{input: go}]}}}
      b: {initial: s, states: {s: }}
cb:
  BOTH:
    roles: {leader: {runs: Stop}, supporter: {runs: Stop}}
    protocol: {use: duo, roles: {leader: a, supporter: b}}
    complete: "me.holding == none"
""")
    g = graphs.behaviour_graph(rules.behaviours)
    assert g.edges["BOTH", "Stop"]["role"] == "leader, supporter"


# -- fsa_graph ---------------------------------------------------------------------------------
def test_fsa_states_hold_their_priority_lists(fsa_g: nx.MultiDiGraph) -> None:
    assert list(fsa_g) == ["searching", "carrying", "supporting", "resting"]
    s = fsa_g.nodes["searching"]
    assert s["initial"] is True and fsa_g.graph["initial"] == "searching"
    assert s["behaviours"] == ["HOMING-WITH-PUCK@supporter", "GET-ITEM", "SAFE-WANDER"]
    assert s["guards"] == ["help_called", "item_seen", ""]
    assert [n for n, a in fsa_g.nodes(data=True) if a["initial"]] == ["searching"]


def test_fsa_transitions_are_labelled_with_their_conditions(rules: RuleSet,
                                                           fsa_g: nx.MultiDiGraph) -> None:
    assert rules.selector is not None
    assert sorted(fsa_g.edges()) == sorted(rules.selector.graph().edges())
    parallel = fsa_g.get_edge_data("supporting", "resting")
    assert [e["label"] for e in parallel.values()] == [
        "dismissed", "any robot where distance < 0.3 and behaviour == 'LEAD-HOME'"]
    assert [e["order"] for e in parallel.values()] == [0, 1]
    holding = fsa_g.get_edge_data("searching", "carrying")[0]
    assert holding["condition"] == "holding" and holding["expression"] == "me.holding != none"


def _tiny_fsa() -> SelectorSpec:
    m = Mark("t.yaml", 1)

    def guard(text: str) -> Guard:
        return Guard(text, SimpleNamespace(text=text), m)

    states = {
        "a": State("a", m, [Rule(None, "A", None, m)],
                   [Transition(guard("to b"), "b", m), Transition(guard("to c"), "c", m),
                    Transition(guard("again and again, as long as it holds"), "a", m)]),
        "b": State("b", m, [Rule(guard("x"), "B", "leader", m), Rule(None, "B2", None, m)],
                   [Transition(guard("sideways to c"), "c", m),
                    Transition(guard("back to a"), "a", m),
                    Transition(guard("on to d"), "d", m)]),
        "c": State("c", m, [Rule(None, "C", None, m)],
                   [Transition(guard("c back to b"), "b", m), Transition(guard("c to d"), "d", m)]),
        "d": State("d", m, [Rule(None, "D", None, m)],
                   [Transition(guard("all the way back up to a, which is far away"), "a", m),
                    Transition(guard("nowhere"), "missing", m)], final=True),
    }
    return SelectorSpec("a", states, m)


def test_fsa_keeps_self_loops_and_drops_transitions_to_unknown_states() -> None:
    g = graphs.fsa_graph(_tiny_fsa())
    assert g.has_edge("a", "a") and "missing" not in g
    assert g.nodes["d"]["final"] is True
    assert g.nodes["b"]["behaviours"] == ["B@leader", "B2"]


# -- tree_graph --------------------------------------------------------------------------------
def test_tree_nodes_follow_the_spec_in_order(tree_spec: spec.Node, tree_g: nx.DiGraph) -> None:
    assert tree_g.number_of_nodes() == spec.count_nodes(tree_spec)
    assert nx.is_arborescence(tree_g) and tree_g.graph["root"] == "0"
    order = list(nx.dfs_preorder_nodes(tree_g, "0", sort_neighbors=lambda ns: sorted(
        ns, key=lambda n: int(n.rsplit(".", 1)[1]))))
    assert [tree_g.nodes[n]["label"] for n in order] == [n.name for n in tree_spec.walk()]
    for parent in tree_g:
        orders = [o for _, _, o in tree_g.out_edges(parent, data="order")]
        assert orders == list(range(len(orders)))


def test_tree_nodes_say_their_kind(tree_g: nx.DiGraph) -> None:
    root = tree_g.nodes["0"]
    assert (root["kind"], root["category"], root["memory"]) == ("sequence", "composite", True)
    timeout = tree_g.nodes["0.1"]
    assert (timeout["kind"], timeout["category"], timeout["param"]) == ("timeout", "decorator",
                                                                        10.0)
    par = tree_g.nodes["0.3"]
    assert (par["kind"], par["policy"]) == ("parallel", "success_on_one")
    leaf = tree_g.nodes["0.0"]
    assert (leaf["kind"], leaf["key"], leaf["params"]["message"]) == (
        "action", "send", "help_call")


def test_tree_conditions_are_leaves(role_spec: spec.Node) -> None:
    g = graphs.tree_graph(role_spec)
    conditions = [a for _, a in g.nodes(data=True) if a["kind"] == "condition"]
    assert [c["key"] for c in conditions] == ["me.holding == none"]
    assert {a["kind"] for _, a in g.nodes(data=True)} >= {"selector", "parallel", "timeout"}


# -- writers -----------------------------------------------------------------------------------
def test_json_round_trips_with_node_link_graph(behaviour_g: nx.DiGraph, fsa_g: nx.MultiDiGraph,
                                               tree_g: nx.DiGraph) -> None:
    for _, g in _all(behaviour_g, fsa_g, tree_g):
        data = json.loads(json.dumps(graphs.to_json(g)))
        back = nx.node_link_graph(data, edges="edges")
        assert nx.utils.graphs_equal(back, g)
        assert back.graph == g.graph


def test_json_has_a_stable_key_order(rules: RuleSet) -> None:
    a = graphs.to_json(graphs.behaviour_graph(rules.behaviours))
    b = graphs.to_json(graphs.behaviour_graph(rules.behaviours))
    assert json.dumps(a) == json.dumps(b)
    node = a["nodes"][0]
    assert next(iter(node)) == "id" and list(node)[1:] == sorted(list(node)[1:])
    assert list(a) == ["directed", "multigraph", "graph", "nodes", "edges"]


def test_graphml_reads_back_with_the_same_nodes_and_edges(
        tmp_path: Path, behaviour_g: nx.DiGraph, fsa_g: nx.MultiDiGraph,
        tree_g: nx.DiGraph) -> None:
    for kind, g in _all(behaviour_g, fsa_g, tree_g):
        path = tmp_path / f"{kind}.graphml"
        draw.render(g, str(path), kind=kind)  # type: ignore[arg-type]
        back = nx.read_graphml(path)
        assert set(back) == set(g)
        assert sorted(back.edges()) == sorted(g.edges())
    back = nx.read_graphml(tmp_path / "fsa.graphml")
    assert back.is_multigraph() and back.nodes["searching"]["initial"] is True
    assert json.loads(back.nodes["searching"]["behaviours"])[1] == "GET-ITEM"
    assert nx.read_graphml(tmp_path / "behaviours.graphml").nodes["Stop"]["line"] > 1


def test_graphml_safe_turns_mixed_attribute_types_into_text() -> None:
    g = nx.DiGraph(meta={"a": 1})
    g.add_node("x", param=3, tags=("a", "b"), gone=None)
    g.add_node("y", param=2.5)
    g.add_edge("x", "y", weight=1.0)
    safe = graphs.graphml_safe(g)
    assert safe.nodes["x"] == {"param": "3", "tags": '["a", "b"]'}
    assert safe.graph == {"meta": '{"a": 1}'} and g.nodes["x"]["param"] == 3


def _parse_dot(text: str) -> Any:
    pydot = pytest.importorskip("pydot")
    with warnings.catch_warnings():  # pydot's parser uses pyparsing's old names
        warnings.simplefilter("ignore", DeprecationWarning)
        parsed = pydot.graph_from_dot_data(text)
    assert parsed, "pydot could not parse the DOT text"
    return parsed[0]


def _dot_names(items: list[Any]) -> set[str]:
    return {str(i.get_name()).strip('"') for i in items} - {"node", "edge", "graph"}


def test_dot_is_valid_and_holds_every_node_and_edge(
        tmp_path: Path, behaviour_g: nx.DiGraph, fsa_g: nx.MultiDiGraph,
        tree_g: nx.DiGraph) -> None:
    for kind, g in _all(behaviour_g, fsa_g, tree_g):
        path = tmp_path / f"{kind}.dot"
        draw.render(g, str(path), kind=kind)  # type: ignore[arg-type]
        dot = _parse_dot(path.read_text(encoding="utf-8"))
        nodes = _dot_names(dot.get_nodes()) | {
            n for sub in dot.get_subgraphs() for n in _dot_names(sub.get_nodes())}
        extra = 1 if kind == "fsa" else 0  # the start arrow
        assert set(map(str, g)) <= nodes
        assert len(dot.get_edges()) == g.number_of_edges() + extra


def test_dot_quotes_awkward_text() -> None:
    g = nx.DiGraph(kind="fsa", initial='say "hi"')
    g.add_node('say "hi"', label='say "hi"\\now\nthen', behaviours=["A"])
    g.add_edge('say "hi"', 'say "hi"', label="a == 'b' and c \\ d")
    dot = _parse_dot(graphs.to_dot(g))
    assert len(dot.get_edges()) == 2


# -- render ------------------------------------------------------------------------------------
def test_unknown_suffix_is_a_mapfocus_error_listing_the_suffixes(tmp_path: Path,
                                                                 tree_g: nx.DiGraph) -> None:
    with pytest.raises(MapFocusError) as err:
        draw.render(tree_g, str(tmp_path / "tree.jpeg"), kind="tree")
    assert isinstance(err.value, draw.RenderError)
    for suffix in (".svg", ".png", ".dot", ".graphml", ".json"):
        assert suffix in str(err.value)
    assert not (tmp_path / "tree.jpeg").exists()


def test_a_graph_of_another_kind_is_refused(tmp_path: Path, fsa_g: nx.MultiDiGraph) -> None:
    with pytest.raises(draw.RenderError, match="'fsa' graph, not 'tree'"):
        draw.render(fsa_g, str(tmp_path / "x.png"), kind="tree")
    with pytest.raises(draw.RenderError, match="unknown graph kind"):
        draw.figure(fsa_g, kind="pie")  # type: ignore[arg-type]


def test_pictures_are_written_and_repeatable(tmp_path: Path, behaviour_g: nx.DiGraph,
                                             fsa_g: nx.MultiDiGraph, tree_g: nx.DiGraph) -> None:
    for kind, g in _all(behaviour_g, fsa_g, tree_g):
        png, svg = tmp_path / f"{kind}.png", tmp_path / f"{kind}.svg"
        draw.render(g, str(png), kind=kind, title=f"The {kind}")  # type: ignore[arg-type]
        draw.render(g, str(svg), kind=kind)  # type: ignore[arg-type]
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
        assert b"<svg" in svg.read_bytes()[:1000] and svg.stat().st_size > 20_000
        again = tmp_path / f"{kind}-again.svg"
        draw.render(g, str(again), kind=kind)  # type: ignore[arg-type]
        assert again.read_bytes() == svg.read_bytes()


def test_json_file_round_trips(tmp_path: Path, fsa_g: nx.MultiDiGraph) -> None:
    path = tmp_path / "fsa.json"
    draw.render(fsa_g, str(path), kind="fsa")
    back = nx.node_link_graph(json.loads(path.read_text(encoding="utf-8")), edges="edges")
    assert nx.utils.graphs_equal(back, fsa_g)


# -- readable at a glance: the layout ----------------------------------------------------------
def _texts(fig: Figure) -> dict[str, Any]:
    """Window extents of the texts the layout placed, by gid."""
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    out = {}
    for text in fig.findobj(Text):
        gid = text.get_gid()
        if gid and text.get_text():
            assert gid not in out, f"two texts with gid {gid}"
            out[gid] = text.get_window_extent(renderer)
    return out


def _assert_readable(fig: Figure) -> dict[str, Any]:
    boxes = _texts(fig)
    nodes = [g for g in boxes if g.startswith("node:")]
    assert nodes, "no node labels"
    for (a, ba), (b, bb) in itertools.combinations(boxes.items(), 2):
        assert not ba.overlaps(bb), f"{a!r} overlaps {b!r}"
    frame = fig.bbox
    for gid, box in boxes.items():
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1, f"{gid!r} leaves the figure"
        assert frame.y0 <= box.y0 and box.y1 <= frame.y1, f"{gid!r} leaves the figure"
    return boxes


def test_behaviour_picture_is_readable_and_has_three_columns(behaviour_g: nx.DiGraph) -> None:
    boxes = _assert_readable(draw.figure(behaviour_g, kind="behaviours"))

    def column(layer: str) -> list[float]:
        return [boxes[f"node:{n}:0"].x0 for n, a in behaviour_g.nodes(data=True)
                if a["layer"] == layer]

    assert max(column("hlb")) < min(column("cb")) and max(column("cb")) < min(column("llb"))
    roles = {boxes[g] for g in boxes if g.startswith("edge:HOMING-WITH-PUCK->")}
    assert len(roles) == 5
    assert {"legend:HLB (high level)", "legend:role leader", "title"} <= set(boxes)


def test_fsa_picture_is_readable(fsa_g: nx.MultiDiGraph) -> None:
    boxes = _assert_readable(draw.figure(fsa_g, kind="fsa"))
    assert sum(1 for g in boxes if g.startswith("edge:")) == fsa_g.number_of_edges()
    initial, later = boxes["node:searching:0"], boxes["node:resting:0"]
    assert initial.y0 > later.y1  # the initial state on top (display y grows upward)


def test_fsa_picture_with_loops_and_crossing_rows_is_readable() -> None:
    g = graphs.fsa_graph(_tiny_fsa())
    boxes = _assert_readable(draw.figure(g, kind="fsa"))
    assert sum(1 for g in boxes if g.startswith("edge:")) == g.number_of_edges()


def test_tree_pictures_are_readable_top_down_and_in_order(tree_g: nx.DiGraph,
                                                          role_spec: spec.Node) -> None:
    boxes = _assert_readable(draw.figure(tree_g, kind="tree"))
    assert boxes["node:0:0"].y0 > boxes["node:0.0:0"].y1  # the root above its children
    lefts = [boxes[f"node:0.{i}:0"].x0 for i in range(tree_g.out_degree("0"))]
    assert lefts == sorted(lefts)
    fig = draw.figure(graphs.tree_graph(role_spec), kind="tree")
    texts = {t.get_gid(): t.get_text() for t in fig.findobj(Text)}
    assert texts["node:0.0:0"].startswith("? ")  # selector
    assert texts["node:0.0.1:0"].startswith("⇉ ")  # parallel
    _assert_readable(fig)


def test_composite_symbols_in_tree_labels(tree_g: nx.DiGraph) -> None:
    fig = draw.figure(tree_g, kind="tree", title="LEAD-HOME")
    texts = {t.get_gid(): t.get_text() for t in fig.findobj(Text)}
    assert texts["node:0:0"] == "→ LEAD-HOME" and texts["title"] == "LEAD-HOME"
    assert texts["node:0.1:0"] == "◇ timeout" and texts["node:0.1:1"] == "10 s"


def test_barycentre_ordering_does_not_add_crossings(behaviour_g: nx.DiGraph) -> None:
    blocks = {n: draw._behaviour_block(n, a) for n, a in behaviour_g.nodes(data=True)}
    lay = draw._behaviour_layers(behaviour_g, blocks)
    before = draw._crossings(lay)
    draw._order(lay)
    assert draw._crossings(lay) <= before
    assert sorted(s for layer in lay.layers for s in layer) == sorted(
        s for layer in draw._behaviour_layers(behaviour_g, blocks).layers for s in layer)


def test_empty_graphs_render(tmp_path: Path) -> None:
    for kind, g in (("behaviours", nx.DiGraph(kind="behaviours")),
                    ("fsa", nx.MultiDiGraph(kind="fsa")), ("tree", nx.DiGraph(kind="tree"))):
        draw.render(g, str(tmp_path / f"{kind}.png"), kind=kind)  # type: ignore[arg-type]
        assert (tmp_path / f"{kind}.png").stat().st_size > 0


@pytest.mark.parametrize("what", ["behaviours", "fsa", "tree"])
def test_pictures_of_the_shipped_rules_are_readable(what: str) -> None:
    """The issue's bar: labels do not overlap on the shipped rules."""
    from mapfocus.lang.rules import load_rules
    from mapfocus.robot.compiler import robot_spec

    shipped = load_rules(Path(__file__).resolve().parents[1] / "rules" / "foraging.yaml")
    assert shipped.selector is not None
    if what == "behaviours":
        g: Any = graphs.behaviour_graph(shipped.behaviours)
    elif what == "fsa":
        g = graphs.fsa_graph(shipped.selector)
    else:
        g = graphs.tree_graph(robot_spec(shipped, "robot"))
    _assert_readable(draw.figure(g, kind=what))  # type: ignore[arg-type]
