"""The exported XML ticked in the real engine (BT.CPP 4, via behaviortreepy)
against the py_trees build of the same spec, with the same scripted leaves.

How: :func:`mapfocus.bt.btcpp.scripted_copy` (``observe=True``) makes the
port-free copy; this module registers its nodes in a
``behaviortreepy.BehaviorTreeFactory``: each leaf a stateful action answering
``script[leaf][tick]``, each ``MFObserve`` a pass-through decorator recording
what its node returned, and the custom nodes (``MFRetry``, ``MFTimeout``,
``MFParallel``'s join, ...) as simple decorators doing what py_trees does.
The py_trees side is ``mapfocus.bt.build.build_tree(spec, lean=False)`` with
leaves answering the same script, ticked with ``root.tick()``.

What is compared, per tick: for every node that was ticked in that tick, the
status it returned (SUCCESS, FAILURE or RUNNING), by the node's position in
``spec.walk()`` order; nodes not ticked are absent. On the py_trees side
that is each behaviour's status when ``root.tick()`` yields it (after its own
update, before a later halt); on the BT.CPP side what the observer around it
saw. That is what both engines define alike: the status a node holds
*between* ticks is not compared, since BT.CPP resets finished children to
IDLE where py_trees keeps their last status (INVALID only after a stop).
Leaves ticked in the same order follow, since a leaf answers only when
ticked and the trees are compared tick by tick. A ``SubTree`` node is
compared as its subtree's root (BT.CPP returns the root's status).
"""

from __future__ import annotations

import random
from collections.abc import Callable
from typing import Any

# The real engine (behaviortreepy) is in the dev extras: imported, not
# importorskip'd, so a missing one fails the suite instead of skipping the
# comparison it exists for.
import behaviortreepy as bt
import py_trees
import pytest
from hypothesis import given
from hypothesis import strategies as st
from py_trees.common import Status

from mapfocus.bt import btcpp
from mapfocus.bt.build import build_tree, walk
from mapfocus.bt.clock import SimClock
from mapfocus.lang.treespec import Composite, Decorator, Leaf, Node, SubtreeCall

STATUSES = ("SUCCESS", "FAILURE", "RUNNING")
Script = Callable[[int, int], str]  # (walk index of a leaf, tick) -> status


# -- the BT.CPP side ------------------------------------------------------------------


class _Engine:
    """A scripted copy registered and built in behaviortreepy."""

    def __init__(self, spec: Node, script: Script, clock: SimClock,
                 edit: Callable[[str], str] = lambda xml: xml) -> None:
        xml, _ = btcpp.tree_xml_with_uids(spec)
        self.positions = btcpp.uid_positions(spec)
        self.nodes = {n.uid: n for n in btcpp.scripted_nodes(xml)}
        self.script, self.clock = script, clock
        self.tick_no = -1
        self.seen: dict[int, str] = {}
        self.state: dict[str, dict[str, Any]] = {}
        f = bt.BehaviorTreeFactory()
        f.register_simple_stateful_action(btcpp.SCRIPTED, self._leaf, self._leaf,
                                          lambda node: None)
        f.register_simple_condition(btcpp.GATE, self._gate)
        f.register_simple_decorator(btcpp.OBSERVE, self._observe)
        f.register_simple_decorator(btcpp.CHILD, self._parallel_child)
        f.register_simple_decorator(btcpp.JOIN, self._join)
        for nid, fn in _DECORATORS.items():
            f.register_simple_decorator(nid, self._custom(fn))
        f.register_behavior_tree_from_text(edit(btcpp.scripted_copy(xml, observe=True)))
        self.tree = f.create_tree("MainTree")
        self.uids: list[tuple[str, int]] = []  # (name, BT.CPP uid) of each leaf ticked

    def tick(self) -> list[tuple[int, str]]:
        self.tick_no += 1
        self.seen = {}
        self.tree.tick_exactly_once()
        self._halts()
        out: dict[int, str] = {}
        for uid, status in self.seen.items():  # in the order the nodes returned
            index = self.positions[uid - 1]
            assert out.setdefault(index, status) == status, (uid, out[index], status)
        return list(out.items())

    def _halts(self) -> None:
        """A node that returned RUNNING below one that then returned SUCCESS or
        FAILURE in the same tick was halted (py_trees: stopped): its next
        tick starts it again, as py_trees initialises it again."""
        done = [u for u, s in self.seen.items() if s != "RUNNING"]
        for uid, status in self.seen.items():
            if status == "RUNNING" and any(a < uid < a + self.nodes[a].size for a in done):
                self._st(str(uid))["last"] = "HALTED"

    # one state per node name, with the tick it was last ticked and what it returned
    def _st(self, name: str) -> dict[str, Any]:
        return self.state.setdefault(name, {"tick": -2, "last": None})

    def _continuing(self, name: str) -> bool:
        """Whether the node was RUNNING at the previous tick (py_trees would
        not initialise it again)."""
        st = self._st(name)
        return bool(st["tick"] == self.tick_no - 1 and st["last"] == "RUNNING")

    def _done(self, name: str, status: str) -> str:
        st = self._st(name)
        st["tick"], st["last"] = self.tick_no, status
        return status

    def _leaf(self, node: Any) -> Any:
        uid = int(node.name())
        self.uids.append((node.name(), node.uid()))
        status = self.script(self.positions[uid - 1], self.tick_no)
        self.seen[uid] = status
        return getattr(bt.NodeStatus, status)

    def _observe(self, status: Any, node: Any) -> Any:
        self.seen[int(node.name())] = status.name
        return status

    def _gate(self, node: Any) -> Any:
        _, uid, *rest = node.name().split(":")
        key = f"{uid}:{rest[0]}" if rest else uid
        if rest:  # a parallel child's gate: its activation is the join's
            join = self._st(uid)
            if not self._continuing(uid) and join.get("reset") != self.tick_no:
                join["done"], join["reset"] = set(), self.tick_no
            done = key in join.setdefault("done", set())
        else:  # a one-shot's gate: once done, forever
            done = bool(self._st(uid).get("fired"))
        return bt.NodeStatus.SUCCESS if done else bt.NodeStatus.FAILURE

    def _parallel_child(self, status: Any, node: Any) -> Any:
        _, uid, i = node.name().split(":")
        join = self._st(uid)
        join.setdefault("children", {})[int(i)] = status.name
        if status.name == "SUCCESS":
            join.setdefault("done", set()).add(f"{uid}:{i}")
        return bt.NodeStatus.RUNNING

    def _join(self, _status: Any, node: Any) -> Any:
        name = node.name()
        ports = self.nodes[int(name)].ports
        children = self._st(name).pop("children", {})
        got = [children[i] for i in sorted(children)]
        one = ports["policy"] == "success_on_one"
        if "FAILURE" in got:
            result = "FAILURE"
        elif ("SUCCESS" in got) if one else all(s == "SUCCESS" for s in got):
            result = "SUCCESS"
        else:
            result = "RUNNING"
        if result != "RUNNING":
            node.halt_node()  # py_trees stops the parallel's running children
        return getattr(bt.NodeStatus, self._done(name, result))

    def _custom(self, fn: Callable[[_Engine, str, str, dict[str, str]], str]) -> Any:
        def tick(status: Any, node: Any) -> Any:
            name = node.name()
            result = fn(self, name, status.name, dict(self.nodes[int(name)].ports))
            if result != "RUNNING" and status.name == "RUNNING":
                node.halt_node()  # py_trees stops a RUNNING child when it decides
            return getattr(bt.NodeStatus, self._done(name, result))
        return tick


def _retry(e: _Engine, name: str, child: str, ports: dict[str, str]) -> str:
    st = e._st(name)
    if not e._continuing(name):
        st["n"] = 0
    if child != "FAILURE":
        return child
    st["n"] += 1
    return "FAILURE" if st["n"] >= int(ports["attempts"]) else "RUNNING"


def _repeat(e: _Engine, name: str, child: str, ports: dict[str, str]) -> str:
    st = e._st(name)
    if not e._continuing(name):
        st["n"] = 0
    if child != "SUCCESS":
        return child
    st["n"] += 1
    return "SUCCESS" if st["n"] >= int(ports["times"]) else "RUNNING"


def _timeout(e: _Engine, name: str, child: str, ports: dict[str, str]) -> str:
    st = e._st(name)
    if not e._continuing(name):
        st["start"] = e.clock()
    if child == "RUNNING" and e.clock() > st["start"] + float(ports["seconds"]):
        return "FAILURE"
    return child


def _one_shot(e: _Engine, name: str, child: str, ports: dict[str, str]) -> str:
    if child == "SUCCESS":
        e._st(name)["fired"] = True
    return child


def _mapping(table: dict[str, str]) -> Callable[[_Engine, str, str, dict[str, str]], str]:
    return lambda e, name, child, ports: table.get(child, child)


_DECORATORS = {
    "MFRetry": _retry, "MFRepeat": _repeat, "MFTimeout": _timeout, "MFOneShot": _one_shot,
    "MFFailureIsRunning": _mapping({"FAILURE": "RUNNING"}),
    "MFRunningIsFailure": _mapping({"RUNNING": "FAILURE"}),
    "MFRunningIsSuccess": _mapping({"RUNNING": "SUCCESS"}),
}


# -- the py_trees side ----------------------------------------------------------------


class _ScriptLeaf(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, index: int, script: Script, ticks: list[int]) -> None:
        super().__init__(name)
        self.index, self.script, self.ticks = index, script, ticks

    def update(self) -> Status:
        return Status[self.script(self.index, self.ticks[0])]


def _py_trees(spec: Node, script: Script, clock: SimClock
              ) -> Callable[[], list[tuple[int, str]]]:
    leaf_indices = iter([i for i, n in enumerate(spec.walk()) if isinstance(n, Leaf)])
    ticks = [-1]
    root = build_tree(spec, clock=clock, lean=False,
                      make_leaf=lambda leaf: _ScriptLeaf(leaf.name, next(leaf_indices),
                                                         script, ticks))
    index = {id(b): i for i, b in enumerate(walk(root))}

    def tick() -> list[tuple[int, str]]:
        ticks[0] += 1
        return [(index[id(b)], b.status.name) for b in root.tick()]
    return tick


# -- the comparison -------------------------------------------------------------------


def _seeded_script(seed: int, weights: tuple[int, int, int] = (2, 2, 3)) -> Script:
    cache: dict[tuple[int, int], str] = {}

    def script(leaf: int, tick: int) -> str:
        key = (leaf, tick)
        if key not in cache:
            rnd = random.Random(f"{seed}:{leaf}:{tick}")
            cache[key] = rnd.choices(STATUSES, weights=weights)[0]
        return cache[key]
    return script


Trace = list[list[tuple[int, str]]]


def traces(spec: Node, script: Script, ticks: int, dt: float = 0.5,
           edit: Callable[[str], str] = lambda xml: xml) -> tuple[Trace, Trace]:
    """(BT.CPP, py_trees) traces of ``spec`` under ``script``: per tick, the
    (walk index, status) of every node that returned, in the order they did."""
    c1, c2 = SimClock(), SimClock()
    engine = _Engine(spec, script, c1, edit)
    py = _py_trees(spec, script, c2)
    a, b = [], []
    for _ in range(ticks):
        a.append(engine.tick())
        b.append(py())
        c1.advance(dt)
        c2.advance(dt)
    return a, b


def _a(name: str) -> Leaf:
    return Leaf(name, "action", "wander")


def _small(kind: str) -> Node:
    """One small tree per composite and decorator of the mapping."""
    kids = (_a("a"), _a("b"), _a("c"))
    if kind.startswith(("sequence", "selector")):
        base, memory = kind.split("/")
        return Composite(kind, base, kids, memory=memory == "memory")  # type: ignore[arg-type]
    if kind.startswith("parallel"):
        _, policy, sync = kind.split("/")
        return Composite(kind, "parallel", kids, policy=policy,  # type: ignore[arg-type]
                         synchronise=sync == "sync")
    param = {"retry": 3, "repeat": 2, "timeout": 1.2}.get(kind)
    inner = Composite("inner", "sequence", kids[:2], memory=True)
    return Composite("top", "sequence", (Decorator(kind, kind, inner, param),  # type: ignore[arg-type]
                                         _a("after")), memory=True)


KINDS = ["sequence/memory", "sequence/reactive", "selector/memory", "selector/reactive",
         "parallel/success_on_all/sync", "parallel/success_on_all/nosync",
         "parallel/success_on_one/nosync", "inverter", "retry", "repeat", "timeout",
         "one_shot", "failure_is_success", "failure_is_running", "success_is_failure",
         "success_is_running", "running_is_failure", "running_is_success"]


WEIGHTS = [(1, 1, 1), (3, 1, 1), (1, 3, 1), (1, 1, 4)]


@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_ticks_alike(kind: str) -> None:
    spec = _small(kind)
    for seed in range(8):
        a, b = traces(spec, _seeded_script(seed, WEIGHTS[seed % 4]), 16)
        assert a == b, (kind, seed)


# -- why these kinds are custom nodes -------------------------------------------------


def _builtin_variant(kind: str) -> Callable[[str], str]:
    """An edit of the scripted copy putting BT.CPP's nearest built-in where
    the custom node of ``kind`` is (with the same parameter)."""
    import xml.etree.ElementTree as ET

    def real_child(el: ET.Element) -> ET.Element:
        # a gated child is <Fallback name="aux.."><MFGate/>child</Fallback>
        if el.tag == "Fallback" and el.get("name", "").startswith("aux"):
            return el[1]
        return el

    def edit(xml: str) -> str:
        root = ET.fromstring(xml)
        for parent in root.iter():
            for i, el in enumerate(list(parent)):
                new = _replace(el, kind, real_child)
                if new is not None:
                    parent.remove(el)
                    parent.insert(i, new)
        return ET.tostring(root, encoding="unicode")
    return edit


def _replace(el: Any, kind: str, real_child: Callable[[Any], Any]) -> Any:
    import xml.etree.ElementTree as ET

    name = el.get("name", "")
    if el.tag == "MFRetry" and kind == "retry":
        new = ET.Element("RetryUntilSuccessful", name=name, num_attempts="3")
    elif el.tag == "MFRepeat" and kind == "repeat":
        new = ET.Element("Repeat", name=name, num_cycles="2")
    elif el.tag == "MFOneShot" and kind == "one_shot":
        new = ET.Element("RunOnce", name=name, then_skip="false")
        new.append(real_child(el[0]))
        return new
    elif el.tag == btcpp.JOIN and kind.startswith("parallel"):
        count = "1" if "success_on_one" in kind else "-1"
        new = ET.Element("Parallel", name=name, success_count=count, failure_count="1")
        for wrapper in el[0]:
            new.append(real_child(wrapper[0]))
        return new
    else:
        return None
    new.extend(list(el))
    return new


@pytest.mark.parametrize("kind", ["retry", "repeat", "one_shot", "parallel/success_on_all/sync",
                                  "parallel/success_on_one/nosync"])
def test_builtin_counterparts_tick_otherwise(kind: str) -> None:
    """BT.CPP's nearest built-in gives another trace for some script: that is
    why the kind is a custom node (RetryUntilSuccessful and Repeat re-tick
    the child in the same tick, RunOnce keeps a FAILURE, Parallel returns at
    a threshold before ticking the later children)."""
    spec = _small(kind)
    differs = [seed for seed in range(8)
               if (lambda ab: ab[0] != ab[1])(traces(spec, _seeded_script(seed, WEIGHTS[seed % 4]),
                                                     16, edit=_builtin_variant(kind)))]
    assert differs, kind


# -- uids, the shipped trees, random trees ---------------------------------------------


def _sub(name: str, node: Node, **args: Any) -> Node:
    """``node`` as the root of an expanded HLB ``name``."""
    import dataclasses
    return dataclasses.replace(node, name=name, call=SubtreeCall(name, args))


def test_uids_are_bt_cpps(tmp_path: Any) -> None:
    """BT.CPP numbers the export's nodes as tree_xml_with_uids does: the copy
    without observers or added nodes has BT.CPP's uid equal to each name (read
    back from the tree XML BT.CPP's FileLogger writes, with its _uid)."""
    import re
    inner = _sub("Inner", Composite("i", "selector", (_a("x"), _a("y")), memory=False))
    outer = _sub("Outer", Composite("o", "sequence", (_a("p"), inner), memory=True))
    spec = Composite("top", "sequence", (outer, Decorator("inverter", "inverter", inner),
                                         _sub("Outer", Composite("o", "sequence", (
                                             _a("p"), inner), memory=True))), memory=True)
    xml, nodes = btcpp.tree_xml_with_uids(spec)
    assert len(nodes) == len(btcpp.uid_positions(spec)) == len(btcpp.scripted_nodes(xml))
    f = bt.BehaviorTreeFactory()
    f.register_simple_stateful_action(btcpp.SCRIPTED, lambda n: bt.NodeStatus.SUCCESS,
                                      lambda n: bt.NodeStatus.SUCCESS, lambda n: None)
    f.register_behavior_tree_from_text(btcpp.scripted_copy(xml))
    tree = f.create_tree("MainTree")
    log = tmp_path / "t.btlog"
    logger = bt.FileLogger(tree, str(log))
    tree.tick_exactly_once()
    logger.flush()
    del logger
    written = log.read_bytes().decode("latin-1")
    pairs = re.findall(r'<(\w+) (?:ID="[^"]*" )?(?:name="(\d+)"|_fullpath="[^"]*?(\d+)")'
                       r'[^>]*?_uid="(\d+)"', written)
    assert len(pairs) == len(nodes)
    assert all(int(a or b) == int(uid) for _, a, b, uid in pairs)
    # and the uid'ed export numbers every node once, from 1
    assert sorted(int(u) for u in re.findall(r'_uid="(\d+)"', xml)) == \
        list(range(1, len(nodes) + 1))


def _robot_spec(rules: str = "rules/foraging.yaml") -> Node:
    from pathlib import Path

    from mapfocus.lang.rules import load_rules
    from mapfocus.robot.compiler import robot_spec
    return robot_spec(load_rules(Path(__file__).parent.parent / rules), "r1")


def _foraging_spec() -> Node:
    return _robot_spec()


def _decided(spec: Node, branch: int, seed: int, switch_every: int = 0) -> Script:
    """A script where the guards say the robot decided ``branch`` (or, with
    ``switch_every``, a branch drawn from the seed every so many ticks), the
    other leaves drawn from the seed."""
    guards = [i for i, n in enumerate(spec.walk())
              if isinstance(n, Leaf) and n.key == btcpp.DECISION_PRIMITIVE]
    rest = _seeded_script(seed, WEIGHTS[seed % 4])

    def script(leaf: int, tick: int) -> str:
        if leaf in guards:
            chosen = branch if not switch_every else random.Random(
                f"{seed}:{tick // switch_every}").randrange(len(guards) + 1)
            return "SUCCESS" if guards.index(leaf) == chosen else "FAILURE"
        return rest(leaf, tick)
    return script


def test_foraging_trees_tick_alike() -> None:
    """Acceptance: the shipped foraging tree of a robot, exported, parsed and
    ticked in BT.CPP against scripted statuses, gives the py_trees trace:
    each robot branch (BRING-ITEM-TO-HOME as supporter and as leader,
    GET-ITEM, idle), and decisions switching between them."""
    spec = _foraging_spec()
    for branch in range(4):
        for seed in range(4):
            a, b = traces(spec, _decided(spec, branch, seed), 30, dt=7.0)
            assert a == b, (branch, seed)
    for seed in range(4):
        a, b = traces(spec, _decided(spec, 0, seed, switch_every=5), 40, dt=7.0)
        assert a == b, seed


def test_sectors_tree_ticks_alike() -> None:
    """The second shipped design (rules/sectors.yaml), each branch."""
    spec = _robot_spec("rules/sectors.yaml")
    branches = sum(1 for n in spec.walk()
                   if isinstance(n, Leaf) and n.key == btcpp.DECISION_PRIMITIVE)
    for branch in range(branches + 1):
        for seed in range(2):
            a, b = traces(spec, _decided(spec, branch, seed), 25, dt=3.0)
            assert a == b, (branch, seed)


def _random_tree(rnd: random.Random, depth: int = 0) -> Node:
    if depth >= 3 or rnd.random() < 0.3:
        return _a(f"l{rnd.randrange(1000)}")
    roll = rnd.random()
    if roll < 0.5:
        kind = rnd.choice(["sequence", "selector", "parallel"])
        kids = tuple(_random_tree(rnd, depth + 1) for _ in range(rnd.randint(1, 3)))
        if kind == "parallel":
            return Composite("p", "parallel", kids,
                             policy=rnd.choice(["success_on_all", "success_on_one"]),
                             synchronise=rnd.random() < 0.5)
        node: Node = Composite(kind, kind, kids, memory=rnd.random() < 0.5)  # type: ignore[arg-type]
    else:
        kind = rnd.choice(sorted(btcpp.MAPPING.keys() - {
            "sequence/memory", "sequence/reactive", "selector/memory", "selector/reactive",
            "parallel", "condition", btcpp.DECISION_PRIMITIVE, btcpp.IDLE_PRIMITIVE}))
        param = {"retry": rnd.randint(1, 3), "repeat": rnd.randint(1, 3),
                 "timeout": rnd.choice([0.7, 1.3, 3.0])}.get(kind)
        node = Decorator(kind, kind, _random_tree(rnd, depth + 1), param)  # type: ignore[arg-type]
    return _sub(f"H{depth}", node) if rnd.random() < 0.2 else node


def test_random_trees_tick_alike() -> None:
    for seed in range(150):
        rnd = random.Random(seed)
        spec = _random_tree(rnd)
        a, b = traces(spec, _seeded_script(seed, WEIGHTS[seed % 4]), 14)
        assert a == b, seed


@given(st.randoms(use_true_random=False), st.integers(0, 3), st.integers(0, 10**6))
def test_hypothesis_trees_tick_alike(rnd: random.Random, weights: int, seed: int) -> None:
    """The same, trees and scripts drawn by hypothesis (shrinks a failure)."""
    spec = _random_tree(rnd)
    a, b = traces(spec, _seeded_script(seed, WEIGHTS[weights]), 12)
    assert a == b
