"""BehaviorTree.CPP format-4 XML: the export checked against its own
TreeNodesModel (by :func:`mapfocus.bt.btcpp.check_model` and by py_trees'
XML parser), the uids, the round trip YAML -> XML -> YAML -> spec, import
diagnostics and the two commands. Golden files: ``tests/data/btcpp/``
(``MAPFOCUS_UPDATE_GOLDEN=1`` rewrites them)."""

from __future__ import annotations

import dataclasses
import os
import types
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import py_trees
import pytest
from helpers import UPDATE_GOLDEN, golden_file
from hypothesis import given
from hypothesis import strategies as st
from py_trees.parsers import behaviour_tree_xml
from py_trees.ports import PortInformation, PortsMixin

from mapfocus.bt import btcpp
from mapfocus.bt.build import build_tree, walk
from mapfocus.cli import main
from mapfocus.diagnostics import Diagnostics
from mapfocus.errors import ConfigError
from mapfocus.lang.behaviourfiles import Expander, _short
from mapfocus.lang.rules import load_rules, load_rules_text
from mapfocus.lang.treespec import Composite, Decorator, Leaf, Node, SubtreeCall
from mapfocus.robot.compiler import robot_spec

DATA = Path(__file__).parent / "data" / "btcpp"
ROOT = Path(__file__).parent.parent


def _robot_spec() -> Node:
    return robot_spec(load_rules(ROOT / "rules" / "foraging.yaml"), "r1")


def _behaviour_trees() -> list[tuple[str, Node]]:
    rules = load_rules(ROOT / "behaviours" / "foraging.yaml")
    return btcpp.behaviour_trees(rules.behaviours)


def _golden(path: Path, text: str) -> None:
    if os.environ.get(UPDATE_GOLDEN) == "1":
        path.write_text(text, encoding="utf-8")
    assert text == path.read_text(encoding="utf-8"), f"{path} differs (review, regenerate)"


# -- the export -----------------------------------------------------------------------


def test_export_of_the_shipped_trees_is_golden() -> None:
    _golden(DATA / "foraging-robot.xml", btcpp.export_xml([("r1", _robot_spec())]) + "\n")
    _golden(DATA / "foraging-behaviours.xml", btcpp.export_xml(_behaviour_trees()) + "\n")


def _exports() -> list[str]:
    spec = _robot_spec()
    return [btcpp.export_xml([("r1", spec)]), btcpp.tree_xml_with_uids(spec, "r1")[0],
            btcpp.export_xml(_behaviour_trees())]


def test_exports_check_against_their_own_model() -> None:
    for xml in _exports():
        assert btcpp.check_model(xml) == []
        root = ET.fromstring(xml)
        declared = {m.get("ID") for m in root.find("TreeNodesModel") or ()}
        used = {el.tag for t in root.iter("BehaviorTree") for el in t.iter()} - {"BehaviorTree"}
        builtins = set(btcpp._BUILTIN_KINDS) | {"SubTree"}
        assert used - builtins <= declared
        # every action's ports are its manifest's, typed
        wander = root.find("TreeNodesModel/Action[@ID='wander']")
        assert wander is not None
        assert {p.get("name"): p.get("type") for p in wander} == {
            "speed": "double", "turn_every": "double", "stuck_after": "double"}


@pytest.mark.parametrize(("edit", "problem"), [
    (lambda x: x.replace("<wander ", "<wandr ", 1).replace("</wander>", "</wandr>"),
     "node 'wandr' is neither a BT.CPP built-in nor declared"),
    (lambda x: x.replace('speed="0.3"', 'sped="0.3"', 1), "port 'sped' is not declared"),
    (lambda x: x.replace('speed="0.3"', 'speed="fast"', 1), "is not a double"),
    (lambda x: x.replace(' type="item"', "", 1), "port 'type' has no default and is not given"),
    (lambda x: x.replace('attempts="20"', 'attempts="2.5"', 1), "is not a int"),
    (lambda x: x.replace('<SubTree ID="GET-ITEM"/>', '<SubTree ID="GET-ITM"/>', 1),
     "SubTree 'GET-ITM' names no BehaviorTree"),
])
def test_check_model_finds(edit: Any, problem: str) -> None:
    xml = edit(btcpp.export_xml([("r1", _robot_spec())]))
    assert any(problem in p for p in btcpp.check_model(xml)), btcpp.check_model(xml)


_TYPES = {"bool": bool, "int": int, "double": float}


def _registry(xml: str) -> dict[str, type]:
    """py_trees classes for every node the document's model declares (and the
    BT.CPP built-ins), with the model's ports: py_trees' parser refuses an
    attribute that is not a port (it becomes an unknown constructor argument)."""
    root = ET.fromstring(xml)
    models = {m.get("ID"): m for tm in root.iter("TreeNodesModel") for m in tm}
    kinds = {**btcpp._BUILTIN_KINDS, **{k: m.tag for k, m in models.items() if m.tag != "SubTree"}}
    reg: dict[str, type] = {}
    for nid, kind in kinds.items():
        model = models.get(nid)
        ports = {p.get("name"): PortInformation(data_type=_TYPES.get(p.get("type", ""), str),
                                                required=p.get("default") is None)
                 for p in (model if model is not None else ())}
        base: type = {"Control": py_trees.composites.Sequence,
                      "Decorator": py_trees.decorators.PassThrough}.get(
            kind, py_trees.behaviour.Behaviour)
        reg[str(nid)] = types.new_class(f"X{len(reg)}", (PortsMixin, base), {"register": False},
                                        lambda ns, b=base, p=ports: ns.update(_body(b, p)))
    return reg


def _body(base: type, ports: dict[str, PortInformation]) -> dict[str, Any]:
    def init(self: Any, name: str, behaviour_class_name: str | None = None, **kw: Any) -> None:
        extra = {"memory": False} if base is py_trees.composites.Sequence else {}
        for meta in ("_uid", "_fullpath"):  # BT.CPP's metadata for Groot2, not ports
            kw.pop(meta, None)
        PortsMixin.__init__(self, name=name, behaviour_class_name=behaviour_class_name,
                            **extra, **kw)
    return {"INPUT_PORTS": ports, "OUTPUT_PORTS": {}, "__init__": init,
            "update": lambda self: py_trees.common.Status.SUCCESS}


def _parse_with_py_trees(xml: str, tmp_path: Path) -> py_trees.behaviour.Behaviour:
    path = tmp_path / "tree.xml"
    path.write_text(xml, encoding="utf-8")
    return behaviour_tree_xml.parse_behaviour_tree_xml(str(path), node_registry=_registry(xml))


def test_py_trees_xml_parser_reads_the_exports(tmp_path: Path) -> None:
    spec = _robot_spec()
    for xml in _exports()[:2]:
        tree = _parse_with_py_trees(xml, tmp_path)
        assert sum(1 for _ in tree.iterate()) == sum(1 for _ in spec.walk())
    trees = _behaviour_trees()
    xml = _exports()[2]
    for tid, tree_spec in trees:  # every tree of the behaviour file, as the main one
        path = tmp_path / "b.xml"
        path.write_text(xml, encoding="utf-8")
        tree = behaviour_tree_xml.parse_behaviour_tree_xml(str(path), main_tree_id=tid,
                                                           node_registry=_registry(xml))
        assert sum(1 for _ in tree.iterate()) == sum(1 for _ in tree_spec.walk())


def test_py_trees_xml_parser_refuses_an_undeclared_port(tmp_path: Path) -> None:
    xml = btcpp.export_xml([("r1", _robot_spec())]).replace('speed="0.3"', 'sped="0.3"', 1)
    with pytest.raises(behaviour_tree_xml.XMLParserError):
        _parse_with_py_trees(xml, tmp_path)


# -- uids -----------------------------------------------------------------------------


def test_uids_line_up_with_the_py_trees_tree() -> None:
    """nodes[uid - 1] is the spec node of each uid, and uid_positions says
    which behaviour of the built py_trees tree (walk order) it is."""
    spec = _robot_spec()
    xml, nodes = btcpp.tree_xml_with_uids(spec, "r1")
    positions = btcpp.uid_positions(spec)
    root = build_tree(spec, clock=lambda: 0.0, lean=False,
                      make_leaf=lambda leaf: py_trees.behaviours.Running(leaf.name))
    built = list(walk(root))
    assert len(nodes) == len(positions) == xml.count("_uid=")
    assert [built[i].name for i in positions] == [n.name for n in nodes]
    walked = list(spec.walk())
    assert all(walked[i] is n for i, n in zip(positions, nodes, strict=True))
    # SubTree uids come in pairs with their subtree's root
    subtrees = [u for u, (i, n) in enumerate(zip(positions, nodes, strict=True), 1)
                if n.call is not None]
    assert subtrees and all(positions[u - 1] == positions[u] for u in subtrees[::2])


# -- the round trip -------------------------------------------------------------------


def _round_trip(trees: list[tuple[str, Node]]) -> dict[str, Node | None]:
    """Each tree exported, imported, loaded and expanded again, by ID."""
    yaml = btcpp.import_xml(btcpp.export_xml(trees), "t.xml",
                            imports=[str(ROOT / "behaviours" / "recruit.yaml"),
                                     str(ROOT / "rules" / "messages.yaml")])
    rules = load_rules_text(yaml, str(ROOT / "imported.yaml"))
    expander = Expander(rules.behaviours, Diagnostics())
    return {tid: expander.expand(tid) for tid, _ in trees}


def test_round_trip_of_the_shipped_trees() -> None:
    trees = _behaviour_trees()
    hlbs = [(t, s) for t, s in trees if "@" not in t]
    assert [t for t, _ in hlbs] == ["GET-ITEM", "NEGOTIATE", "STAY-WITH-MATE"]
    back = _round_trip(hlbs)
    assert all(back[t] == s for t, s in hlbs)
    # A CB role's body (what its 'runs:' says), as an HLB of the role's name.
    bodies = []
    for tid, role in trees:
        if "@" in tid:
            body = next(n for n in role.walk()
                        if isinstance(n, Composite) and n.kind == "parallel").children[1]
            bodies.append((tid, dataclasses.replace(body, name=tid)))
    back = _round_trip(bodies)
    assert len(bodies) == 2 and all(back[t] == s for t, s in bodies)


_ACTIONS = [("wander", {"speed": 0.3}), ("wait", {"seconds": 0.5}), ("catch_item", {}),
            ("move_to_home", {"speed": 0.3, "tolerance": 1.0})]
_CONDITIONS = ["any item where distance < 1", "me.holding == none",
               "not any robot where distance < 0.5 and id != me.id"]


def _leaves() -> st.SearchStrategy[Node]:
    def action(i: int, name: str | None) -> Node:
        key, params = _ACTIONS[i]
        return Leaf(name or key, "action", key, dict(params))
    actions = st.builds(action, st.integers(0, len(_ACTIONS) - 1),
                        st.sampled_from([None, "Act", "Walk", "Rest"]))
    conditions = st.sampled_from(_CONDITIONS).map(lambda c: Leaf(_short(c), "condition", c, {}))
    return actions | conditions


def _extend(children: st.SearchStrategy[Node]) -> st.SearchStrategy[Node]:
    many = st.lists(children, min_size=1, max_size=3).map(tuple)
    seq_sel = st.builds(lambda kind, kids, memory, label: Composite(label or kind, kind, kids,
                                                                   memory=memory),
                        st.sampled_from(["sequence", "selector"]), many, st.booleans(),
                        st.sampled_from([None, "first", "then"]))
    parallel = st.builds(lambda kids, policy, sync: Composite("parallel", "parallel", kids,
                                                              policy=policy, synchronise=sync),
                         many, st.sampled_from(["success_on_all", "success_on_one"]),
                         st.booleans())
    plain = st.builds(lambda kind, child: Decorator(kind, kind, child), st.sampled_from([
        "inverter", "one_shot", "failure_is_success", "failure_is_running",
        "success_is_failure", "success_is_running", "running_is_failure",
        "running_is_success"]), children)
    counted = st.builds(lambda kind, n, child: Decorator(kind, kind, child, n),
                        st.sampled_from(["retry", "repeat"]), st.integers(1, 5), children)
    timeout = st.builds(lambda s, child: Decorator("timeout", "timeout", child, s),
                        st.sampled_from([0.5, 2.0, 60.0]), children)
    return seq_sel | parallel | plain | counted | timeout


def _with_subtrees(tree: Node) -> Node:
    """Some composites become HLBs (SubTrees), each of its own name."""
    counter = [0]

    def visit(node: Node, top: bool) -> Node:
        if isinstance(node, Composite):
            node = dataclasses.replace(node, children=tuple(visit(c, False)
                                                            for c in node.children))
        elif isinstance(node, Decorator):
            node = dataclasses.replace(node, child=visit(node.child, False))
        if isinstance(node, Composite) and not top and node.name == "then":
            counter[0] += 1
            name = f"H{counter[0]}"
            return dataclasses.replace(node, name=name, call=SubtreeCall(name, {}))
        return node
    return visit(tree, True)


@given(st.recursive(_leaves(), _extend, max_leaves=12))
def test_round_trip_of_generated_trees(tree: Node) -> None:
    tree = dataclasses.replace(_with_subtrees(tree), name="Main")
    assert _round_trip([("Main", tree)])["Main"] == tree


# -- import diagnostics ---------------------------------------------------------------

BAD = sorted(p.name for p in (DATA / "bad").glob("*.xml"))


def _import_lines(case: str) -> list[str]:
    text = (DATA / "bad" / case).read_text(encoding="utf-8")
    try:
        btcpp.import_xml(text, case)
    except ConfigError as exc:
        return [d.format() for d in exc.diagnostics]
    return []


_golden_imports = golden_file(
    DATA / "import-errors.txt",
    ["# Expected diagnostics of import-xml for tests/data/btcpp/bad/*.xml; regenerate with",
     "# MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_btcpp_xml.py -k diagnostics"],
    BAD, _import_lines)


@pytest.mark.parametrize("case", BAD)
def test_import_diagnostics(case: str) -> None:
    lines = _import_lines(case)
    assert lines, f"{case} imports without an error"
    assert lines == _golden_imports()[case]


# -- the commands ---------------------------------------------------------------------


def test_export_and_import_commands(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "b.xml"
    assert main(["export-xml", str(ROOT / "behaviours" / "foraging.yaml"), "-o", str(out)]) == 0
    assert btcpp.check_model(out.read_text(encoding="utf-8")) == []
    assert main(["export-xml", str(ROOT / "scenarios" / "foraging.yaml"), "--robot", "r2"]) == 0
    printed = capsys.readouterr().out
    assert 'main_tree_to_execute="r2"' in printed and "<MFDecisionIs" in printed
    for sub in ("rules", "behaviours"):
        (tmp_path / sub).mkdir()
    for name in ("behaviours/recruit.yaml", "rules/messages.yaml"):
        (tmp_path / name).write_text((ROOT / name).read_text(encoding="utf-8"),
                                     encoding="utf-8")
    yaml = tmp_path / "behaviours" / "imported.yaml"
    assert main(["import-xml", str(out), "-o", str(yaml), "--imports", "recruit.yaml",
                 "../rules/messages.yaml"]) == 0
    capsys.readouterr()
    assert main(["validate", str(yaml)]) == 0


def test_a_required_parameter_is_a_blackboard_port(tmp_path: Path) -> None:
    """An HLB exported on its own has its required parameters unbound: they
    are BT.CPP blackboard ports ({name}, a SubTree port without a default),
    and come back as the HLB's parameters ($name) in a file that validates."""
    src = tmp_path / "b.yaml"
    src.write_text("""version: 1
kind: behaviours
llb:
  Go:
    params: {speed: {kind: float}}
    action: move_to_home
    with: {speed: $speed, tolerance: 1.0}
hlb:
  GO-HOME:
    params: {fast: {kind: float}, careful: {kind: bool, default: true}}
    tree:
      sequence:
        memory: true
        children:
          - condition: "$careful"
          - Go: {speed: $fast}
""", encoding="utf-8")
    xml = btcpp.export_xml(btcpp.behaviour_trees(load_rules(src).behaviours))
    assert 'speed="{fast}"' in xml and '<input_port name="fast" type="double"/>' in xml
    assert btcpp.check_model(xml) == []
    back = load_rules_text(btcpp.import_xml(xml, "b.xml"), str(tmp_path / "c.yaml"))
    params = back.behaviours.defs["GO-HOME"].params
    assert (params["fast"].kind, params["fast"].required) == ("float", True)
    assert params["careful"].default is True


@pytest.mark.parametrize(("argv", "code", "message"), [
    (["export-xml", "scenarios/foraging.yaml"], 1, "error[export-scenario]"),
    (["export-xml", "scenarios/foraging.yaml", "--robot", "r9"], 1, "error[unknown-robot]"),
    (["export-xml", "behaviours/foraging.yaml", "--behaviour", "GET-ITM"], 1,
     "did you mean 'GET-ITEM'?"),
    (["export-xml", "behaviours/foraging.yaml", "--robot", "r1", "--behaviour", "x"], 2,
     "not allowed with argument"),
    (["export-xml", "behaviours/missing.yaml"], 1, "missing.yaml"),
    (["import-xml", "tests/data/btcpp/missing.xml"], 1, "cannot read"),
    (["import-xml", "tests/data/btcpp/bad/unknown-node.xml"], 1, "error[btcpp-unknown-node]"),
    (["import-xml", "README.md"], 1, "error[btcpp-xml]"),
])
def test_command_errors(argv: list[str], code: int, message: str,
                        capsys: pytest.CaptureFixture[str], monkeypatch: Any) -> None:
    monkeypatch.chdir(ROOT)
    if code == 2:
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
    else:
        assert main(argv) == code
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and "internal error" not in err
