"""Condition leaves keep a state-free condition's result while its inputs stand.

:class:`mapfocus.robot.compiler.ConditionLeaf` computes a pure condition that reads
nothing of the robot's state again only when the focused map's objects of
the types it quantifies over changed (:meth:`FocusedMap.type_version`);
these tests prove that it does compute again whenever they change, and
never keeps the result of a condition that could change otherwise.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from py_trees.common import Status

from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.lang.conditions import DEFAULT_FUNCTIONS, Condition, compile_condition
from mapfocus.lang.rules import RuleSet, load_rules
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.space import Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.actions import RobotContext
from mapfocus.robot.compiler import ConditionLeaf, RobotView
from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def rules() -> RuleSet:
    return load_rules(ROOT / "rules" / "foraging.yaml")


def _condition(rules: RuleSet, text: str, **kwargs: Any) -> Condition:
    c = compile_condition(text, origin=Mark("<test>"), types=rules.types,
                          diagnostics=Diagnostics(), **kwargs)
    assert c is not None
    return c


class _Counted:
    """A condition that counts its evaluations (the leaf's memo is set from the
    real one when the leaf is built, so the spy is swapped in afterwards)."""

    def __init__(self, condition: Condition) -> None:
        self.condition, self.evaluations = condition, 0

    def test(self, view: Any, counter: Any = None) -> bool:
        self.evaluations += 1
        return self.condition.test(view, counter)


def _leaf(rules: RuleSet, text: str, params: dict[str, Any] | None = None,
          kinds: dict[str, str] | None = None) -> tuple[ConditionLeaf, _Counted, FocusedMap]:
    world = ScriptedWorld(items={}, robots=[RobotSpec("r0", (1.0, 1.0))], seed=1)
    fm = FocusedMap()
    ctx = RobotContext("r0", world.robot("r0"), fm, np.random.default_rng(0))
    leaf = ConditionLeaf(text, _condition(rules, text, params=kinds or {}),
                         RobotView(ctx, params))
    spy = _Counted(leaf.condition)
    leaf.condition = spy  # type: ignore[assignment]
    return leaf, spy, fm


def _tick(leaf: ConditionLeaf) -> Status:
    leaf.tick_once()
    return leaf.status


def test_what_conditions_read_is_known(rules: RuleSet) -> None:
    facts = {text: (c.reads_state, c.pure) for text in (
        "any item where held_by == none", "count item > 2", "me.holding != none",
        "any item where distance < 0.2", "any communication where age < 3",
        "min_distance item < 1.0", "any robot where id != me.partner",
        "any robot where dist(x, y, 0.0, 0.0) < 1.0")
        for c in [_condition(rules, text)]}
    assert facts == {
        "any item where held_by == none": (False, True), "count item > 2": (False, True),
        "me.holding != none": (True, True), "any item where distance < 0.2": (True, True),
        "any communication where age < 3": (True, True),
        "min_distance item < 1.0": (True, True),
        "any robot where id != me.partner": (True, True),
        "any robot where dist(x, y, 0.0, 0.0) < 1.0": (False, True)}
    functions = DEFAULT_FUNCTIONS.copy()
    functions.register("coin", params=[], returns="number")(lambda: 0.5)
    c = _condition(rules, "coin() < 1.0", functions=functions)
    assert (c.reads_state, c.pure) == (False, False)  # a user's function may read anything


def test_kept_result_is_recomputed_when_its_type_changes(rules: RuleSet) -> None:
    leaf, spy, fm = _leaf(rules, "any item where held_by == none")
    assert _tick(leaf) is Status.FAILURE and spy.evaluations == 1
    assert _tick(leaf) is Status.FAILURE and spy.evaluations == 1  # nothing changed
    fm._insert(WorldObject("r1", "robot", Point(2.0, 2.0)))  # another type: kept
    assert _tick(leaf) is Status.FAILURE and spy.evaluations == 1
    fm._insert(WorldObject("i1", "item", Point(3.0, 3.0)))  # an item: computed again
    assert _tick(leaf) is Status.SUCCESS and spy.evaluations == 2
    fm._update(WorldObject("i1", "item", Point(3.0, 3.0), {"held_by": "r1"}))
    assert _tick(leaf) is Status.FAILURE and spy.evaluations == 3
    fm._update(WorldObject("i1", "item", Point(3.0, 3.0)))
    assert _tick(leaf) is Status.SUCCESS and spy.evaluations == 4
    fm._delete("i1")
    assert _tick(leaf) is Status.FAILURE and spy.evaluations == 5
    # An object changing type leaves its old type's objects too.
    fm._insert(WorldObject("x", "item", Point(0.0, 0.0)))
    assert _tick(leaf) is Status.SUCCESS and spy.evaluations == 6
    fm._update(WorldObject("x", "home", Point(0.0, 0.0)))
    assert _tick(leaf) is Status.FAILURE and spy.evaluations == 7


def test_a_new_focused_map_is_a_new_input(rules: RuleSet) -> None:
    leaf, spy, fm = _leaf(rules, "any item where held_by == none")
    assert _tick(leaf) is Status.FAILURE
    other = FocusedMap()
    other._insert(WorldObject("i1", "item", Point(3.0, 3.0)))
    fm._insert(WorldObject("r1", "robot", Point(2.0, 2.0)))  # the same versions as other's
    assert (other.version, other.type_version("item")) == (fm.version, 1)
    leaf.view.context.focused_map = other
    assert _tick(leaf) is Status.SUCCESS and spy.evaluations == 2


def test_parameter_conditions_are_computed_once(rules: RuleSet) -> None:
    leaf, spy, _ = _leaf(rules, "not $leading", {"leading": False}, {"leading": "bool"})
    assert [_tick(leaf) for _ in range(5)] == [Status.SUCCESS] * 5
    assert spy.evaluations == 1


def test_conditions_reading_the_state_are_computed_every_tick(rules: RuleSet) -> None:
    leaf, spy, fm = _leaf(rules, "any item where distance < 5.0")
    fm._insert(WorldObject("i1", "item", Point(3.0, 3.0)))
    assert [_tick(leaf) for _ in range(3)] == [Status.SUCCESS] * 3
    assert spy.evaluations == 3
