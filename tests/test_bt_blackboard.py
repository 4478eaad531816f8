"""Many robots' trees in one process share py_trees' global blackboard; each
must stay inside its own namespace ``/<robot id>``.

Fifty robots each get a tree whose leaves read and write ``battery`` and
``odometer`` through their own :class:`py_trees.blackboard.Client` (namespace
``/<robot id>``, keys registered READ or WRITE). The trees are ticked
interleaved in a shuffled order; the activity stream must show every client
touching only its robot's keys, and each robot must end exactly as if it had
been ticked alone.
"""

from __future__ import annotations

import random

import py_trees
import pytest
from py_trees.blackboard import Blackboard, Client
from py_trees.common import Access, Status

from mapfocus.bt import lean as bt_lean
from mapfocus.bt.build import build_tree, status_line
from mapfocus.bt.clock import SimClock
from mapfocus.lang.treespec import Composite, Leaf

ROBOTS, ROUNDS = 50, 30

SPEC = Composite("robot", "selector", memory=False, children=(
    Composite("work", "sequence", memory=False, children=(
        Leaf("charged?", "condition", "battery > 0.3"),
        Leaf("drive", "action", "drive"),
    )),
    Leaf("recharge", "action", "recharge"),
))


class _Robotic:
    """Leaf behaviour shared by the stock and lean classes: a client of its
    robot's namespace, the keys it needs, and what the leaf does."""

    def _attach(self, robot: str, key: str, drain: float) -> None:
        self.robot, self.key, self.drain = robot, key, drain
        self.bb = Client(name=f"{robot}:{key}", namespace=f"/{robot}")
        if key == "charged?":
            self.bb.register_key("battery", access=Access.READ)
        else:
            self.bb.register_key("battery", access=Access.WRITE)
            self.bb.register_key("odometer", access=Access.WRITE)

    def update(self) -> Status:
        if self.key == "charged?":
            return Status.SUCCESS if self.bb.battery > 0.3 else Status.FAILURE
        if self.key == "drive":
            self.bb.battery = self.bb.battery - self.drain
            self.bb.odometer = self.bb.odometer + 1
            return Status.RUNNING
        self.bb.battery = 1.0
        return Status.SUCCESS


class StockRobotic(_Robotic, py_trees.behaviour.Behaviour):
    def __init__(self, robot: str, key: str, drain: float) -> None:
        super().__init__(key)
        self._attach(robot, key, drain)


class LeanRobotic(_Robotic, bt_lean.LeanBehaviour):
    def __init__(self, robot: str, key: str, drain: float) -> None:
        super().__init__(key)
        self._attach(robot, key, drain)


def make_robot(i: int, *, lean: bool) -> py_trees.trees.BehaviourTree:
    robot = f"r{i}"
    init = Client(name=f"{robot}:init", namespace=f"/{robot}")
    for key in ("battery", "odometer"):
        init.register_key(key, access=Access.WRITE)
    init.battery, init.odometer = 1.0, 0
    drain = 0.05 + 0.01 * (i % 7)  # robots drain differently, so their values differ
    cls = LeanRobotic if lean else StockRobotic
    root = build_tree(SPEC, make_leaf=lambda leaf: cls(robot, leaf.name, drain),
                      clock=SimClock(), lean=lean)
    return bt_lean.behaviour_tree(root) if lean else py_trees.trees.BehaviourTree(root)


def alone(i: int, *, lean: bool) -> tuple[float, int, str]:
    """Robot i ticked ROUNDS times with nobody else on the blackboard."""
    Blackboard.clear()
    tree = make_robot(i, lean=lean)
    for _ in range(ROUNDS):
        tree.tick()
    values = Blackboard.storage[f"/r{i}/battery"], Blackboard.storage[f"/r{i}/odometer"]
    return values[0], values[1], status_line(tree.root)


@pytest.mark.parametrize("lean", [True, False], ids=["lean", "stock"])
def test_fifty_robots_stay_in_their_namespaces(lean: bool) -> None:
    Blackboard.enable_activity_stream(maximum_size=1_000_000)
    trees = [make_robot(i, lean=lean) for i in range(ROBOTS)]
    owner = {cid: name.split(":")[0] for cid, name in Blackboard.clients.items()}
    order = list(range(ROBOTS))
    rng = random.Random(7)
    for _ in range(ROUNDS):
        rng.shuffle(order)
        for i in order:
            trees[i].tick()

    stream = Blackboard.activity_stream
    assert stream is not None and len(stream.data) > ROBOTS * ROUNDS
    for item in stream.data:
        assert item.key.startswith(f"/{owner[item.client_id]}/"), (item.client_name, item.key)
        assert item.activity_type != "ACCESS_DENIED"
    assert set(Blackboard.storage) == {f"/r{i}/{key}" for i in range(ROBOTS)
                                       for key in ("battery", "odometer")}

    together = [(Blackboard.storage[f"/r{i}/battery"], Blackboard.storage[f"/r{i}/odometer"],
                 status_line(trees[i].root)) for i in range(ROBOTS)]
    assert len({t[:2] for t in together}) > 1  # the robots did not all do the same
    assert together == [alone(i, lean=lean) for i in range(ROBOTS)]


def test_a_robot_cannot_reach_another_robots_keys() -> None:
    make_robot(0, lean=True)
    make_robot(1, lean=True)
    other = Client(name="r0:probe", namespace="/r0")
    other.register_key("battery", access=Access.READ)
    assert other.battery == 1.0
    with pytest.raises(AttributeError):
        other.get("/r1/battery")
    with pytest.raises(AttributeError):
        other.set("/r1/battery", 0.0)
    assert Blackboard.storage["/r1/battery"] == 1.0
