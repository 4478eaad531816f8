"""The shipped foraging rules compile into genuine py_trees trees, one per robot,
that render with py_trees' display functions, tick inside BehaviourTree, keep
their blackboard keys apart, and switch behaviour by priority interrupts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import py_trees
import pytest

from mapfocus.lang.rules import RuleSet, load_rules
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.robot.actions import RobotContext
from mapfocus.robot.compiler import DECISION_KEY, compile_robot
from mapfocus.robot.team import Team
from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def rules() -> RuleSet:
    return load_rules(ROOT / "rules" / "foraging.yaml")


def _world(n: int, seed: int = 3) -> ScriptedWorld:
    return ScriptedWorld(items={f"i{k}": (2.0 + k, 3.0 + 0.5 * k) for k in range(3)},
                         robots=[RobotSpec(f"r{k}", (1.0 + 2 * k, 5.0)) for k in range(n)],
                         seed=seed)


def test_compiled_tree_is_a_py_trees_tree_that_renders(rules: RuleSet) -> None:
    world = _world(1)
    robot = world.robot("r0")
    ctx = RobotContext("r0", robot, FocusedMap(), np.random.default_rng(0))
    brain = compile_robot(rules, ctx)
    assert isinstance(brain.tree, py_trees.trees.BehaviourTree)
    root = brain.tree.root
    assert isinstance(root, py_trees.composites.Selector)
    names = [b.name for b in root.iterate()]
    assert len(names) >= 30
    for expected in ("GET-ITEM", "BRING-ITEM-TO-HOME@leader", "BRING-ITEM-TO-HOME@supporter",
                     "Wander", "CatchItem", "Call", "WaitForAMate", "AnswerYes", "GoToMate",
                     "Support", "GoToHome", "EnterHomeArea", "idle"):
        assert expected in names
    ascii_tree = py_trees.display.ascii_tree(root)
    assert "GET-ITEM" in ascii_tree and "BRING-ITEM-TO-HOME as leader" in ascii_tree
    dot = py_trees.display.dot_tree(root)
    assert "GoToItem" in dot.to_string()
    brain.step()
    assert root.status in (py_trees.common.Status.RUNNING, py_trees.common.Status.SUCCESS)


def test_robots_keep_their_blackboard_keys_apart(rules: RuleSet) -> None:
    team = Team.build(rules, _world(4), seed=1)
    team.run(30)
    bb = py_trees.blackboard.Blackboard
    for rid in team.members:
        assert bb.storage[f"/{rid}/{DECISION_KEY}"] == team.members[rid].brain.last.key  # type: ignore[union-attr]
    assert len(bb.metadata) >= 4
    for key, meta in bb.metadata.items():
        robot = key.split("/")[1]
        users = {bb.clients[c] for c in (*meta.read, *meta.write)}
        # every reader and writer of /rK/... is one of rK's own behaviours
        assert users and all(name.startswith(f"{robot}:") for name in users), (key, users)


def test_decision_switch_preempts_the_running_branch_once(rules: RuleSet) -> None:
    world = _world(1)
    ctx = RobotContext("r0", world.robot("r0"), FocusedMap(), np.random.default_rng(0))
    brain = compile_robot(rules, ctx)
    stops: list[str] = []
    branches = {b.name: b for b in brain.tree.root.children}
    getitem = branches["GET-ITEM"].children[1]  # the GET-ITEM tree under its guard
    original = getitem.stop

    def counting_stop(new_status: py_trees.common.Status) -> None:
        if getitem.status == py_trees.common.Status.RUNNING:
            stops.append(str(new_status))
        original(new_status)

    getitem.stop = counting_stop  # type: ignore[method-assign]
    brain.commit(brain.decide())
    brain.tick()
    assert getitem.status == py_trees.common.Status.RUNNING  # wandering
    decision = brain.last
    assert decision is not None and decision.key == "GET-ITEM"
    brain.commit_key("BRING-ITEM-TO-HOME@supporter")
    brain.tick()
    brain.tick()
    assert stops == ["Status.INVALID"]


def test_team_runs_deterministically(rules: RuleSet) -> None:
    def trace(seed: int) -> str:
        team = Team.build(rules, _world(3, seed), seed=seed)
        team.run(200)
        return team.world.trace_sha256()

    assert trace(4) == trace(4)
