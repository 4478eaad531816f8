"""Bindings and memory (issue 11, point 2): per-robot ``variables:``, the ``set``
action, selections that yield an object (``nearest``, ``argmin``, ``argmax``),
and actions aimed at an expression (``move_to`` ``target:``, ``go_to`` ``robot:``).

``tests/data/variables`` holds one semantically wrong file per case; its
``expected.txt`` is the exact output of validating each on its own; regenerate
it with ``MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_variables.py -k golden``
and review the diff by eye.
"""

from __future__ import annotations

import functools
import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers import rule_corpus
from hypothesis import given, settings
from hypothesis import strategies as st

from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.errors import ConfigError
from mapfocus.lang.conditions import MapView, compile_condition
from mapfocus.lang.jsonschemas import file_schema
from mapfocus.lang.rules import TOP_KEYS, RuleSet, load_rules, load_rules_text
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.objecttypes import AttributeSpec, ObjectType, TypeRegistry
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.actions import RobotContext
from mapfocus.robot.compiler import compile_robot
from mapfocus.robot.team import Team
from mapfocus.sim.kinematic import HomeArea, RobotSpec, ScriptedWorld

ROOT = Path(__file__).resolve().parents[1]
_CORPUS = rule_corpus("variables", "tests/test_variables.py")
CORPUS, CASES = _CORPUS.folder, _CORPUS.cases


# -- selections in the condition language -------------------------------------------------------
TYPES = TypeRegistry({"item": ObjectType("item", {"held_by": AttributeSpec("held_by", "id")}),
                      "robot": ObjectType("robot")})


def _value(text: str, objects: list[WorldObject], me: RobotState | None = None,
           variables: dict[str, Any] | None = None) -> Any:
    sink = Diagnostics()
    cond = compile_condition(text, origin=Mark("t.yaml"), types=TYPES, diagnostics=sink,
                             expect=None, variables={"target": "id", "n": "int"})
    assert cond is not None, [d.format() for d in sink.items]
    return cond.evaluate(MapView(objects, me or RobotState("r1"), variables=variables or {}))


ITEMS = [WorldObject("i1", "item", Point(3, 0)),
         WorldObject("i2", "item", Point(1, 0), attributes={"held_by": "r9"}),
         WorldObject("i3", "item", Point(2, 0)),
         WorldObject("i4", "item", EVERYWHERE)]


@pytest.mark.parametrize(("text", "want"), [
    ("nearest item", "i2"),
    ("nearest item where held_by == none", "i3"),
    ("nearest(item where held_by == none)", "i3"),  # the call form of any quantifier
    ("argmin(item where held_by == none, distance)", "i3"),
    ("argmax(item where everywhere == false, x)", "i1"),
    ("argmax(item where held_by == none, distance)", "i4"),  # EVERYWHERE is inf away
    ("argmax(item where held_by == none and not everywhere, distance)", "i1"),
    ("nearest robot", None),  # nothing matches: none
    ("nearest item where x > 5", None),
    ("count(item where held_by == none)", 3),
    ("(nearest item where held_by == none) == var.target", True),
])
def test_selections_yield_the_chosen_objects_id(text: str, want: Any) -> None:
    assert _value(text, ITEMS, variables={"target": "i3"}) == want


def test_a_selection_is_an_id_and_ties_go_to_the_smallest_id() -> None:
    twins = [WorldObject("b", "item", Point(1, 0)), WorldObject("a", "item", Point(-1, 0)),
             WorldObject("c", "item", Point(0, 1))]
    assert _value("nearest item", twins) == "a"
    assert _value("argmax(item, distance)", twins) == "a"
    sink = Diagnostics()
    cond = compile_condition("nearest item", origin=Mark("t.yaml"), types=TYPES,
                             diagnostics=sink, expect=None)
    assert cond is not None and cond.result_type == "id" and cond.reads_state


def test_a_none_or_nan_key_never_wins() -> None:
    objs = [WorldObject("a", "item", Point(math.nan, 0)), WorldObject("b", "item", Point(5, 0))]
    assert _value("argmin(item, x)", objs) == "b"
    assert _value("argmax(item, x)", objs) == "b"
    assert _value("nearest item", objs) == "b"


@pytest.mark.parametrize(("text", "code", "col"), [
    ("argmin item", "cond-syntax", 7),
    ("argmin(item where held_by == none)", "cond-syntax", 33),
    ("argmax(item, id)", "cond-type", 13),
    ("nearest itme", "cond-unknown-type", 8),
    ("nearest(item where held_by == none", "cond-syntax", 34),
    ("nearest item + 1", "cond-type", 13),
])
def test_selection_mistakes_are_located(text: str, code: str, col: int) -> None:
    sink = Diagnostics()
    assert compile_condition(text, origin=Mark("t.yaml", 1, 1), types=TYPES, diagnostics=sink,
                             expect=None) is None
    first = sink.sorted()[0]
    assert (first.code, first.mark.col) == (code, col + 1), first.format()


# -- the variables: section -----------------------------------------------------------------
def test_variables_is_a_top_level_key_of_both_file_kinds_and_in_their_json_schemas() -> None:
    for kind in ("rules", "behaviours"):
        assert "variables" in TOP_KEYS[kind]
        decl, shorthand = file_schema(kind)["properties"]["variables"]["additionalProperties"][
            "anyOf"]
        kinds = ["id", "str", "int", "float", "bool", "point"]
        assert decl["properties"]["kind"]["enum"] == shorthand["enum"] == kinds
        assert decl["required"] == ["kind"]


def test_shipped_json_schemas_are_regenerated() -> None:
    import json

    for kind in ("rules", "behaviours"):
        shipped = json.loads((ROOT / "schemas" / f"{kind}.json").read_text())
        assert "variables" in shipped["properties"], f"regenerate schemas/{kind}.json"


def test_declared_variables_reach_conditions_and_their_defaults_are_typed() -> None:
    rules = load_rules_text("""
version: 1
kind: rules
variables:
  target: {kind: id, default: none}
  quoted: {kind: str, default: "none"}
  n: {kind: int, default: 2}
  goal: {kind: point, default: [1, 2]}
  seen: bool
conditions:
  chosen: "var.target != none and var.n > 1 and not var.seen"
""")
    assert {k: v.default for k, v in rules.variables.items()} == {
        "target": None, "quoted": "none", "n": 2, "goal": Point(1.0, 2.0), "seen": None}
    assert rules.variables["seen"].kind == "bool"


def test_a_variable_declared_alike_in_two_files_is_one_variable(tmp_path: Path) -> None:
    (tmp_path / "a.yaml").write_text("version: 1\nkind: rules\n"
                                     "variables: {target: {kind: id, default: none}}\n")
    (tmp_path / "b.yaml").write_text("version: 1\nkind: rules\nimports: [a.yaml]\n"
                                     "variables: {target: {kind: id, default: none}}\n"
                                     "conditions: {c: 'var.target == none'}\n")
    assert list(load_rules(tmp_path / "b.yaml").variables) == ["target"]


def test_undeclared_variables_are_still_an_error_without_a_variables_section() -> None:
    with pytest.raises(ConfigError) as err:
        load_rules_text("version: 1\nkind: rules\nconditions: {c: 'var.x == none'}\n")
    assert "cond-unknown-variable" in str(err.value)
    assert "declare" not in str(err.value) or "no variables are declared" in str(err.value)


# -- the corpus ---------------------------------------------------------------------------------
_diagnostics, _golden = _CORPUS.diagnostics, _CORPUS.golden


@pytest.mark.parametrize("case", CASES)
def test_golden_each_wrong_file_gives_exactly_its_located_diagnostics(case: str) -> None:
    got = _diagnostics(case)
    assert got, f"{case} validates"
    assert got == _golden()[f"{case}"]
    assert all(line.startswith(case) for line in got)


def test_the_corpus_covers_every_new_code() -> None:
    codes = {line.split("error[")[1].split("]")[0]
             for lines in _golden().values() for line in lines}
    assert {"variable-kind", "variable-default", "variable-name", "variable-conflict",
            "unknown-variable", "expr-type", "cond-unknown-variable", "missing-param",
            "param-type", "cond-syntax", "cond-type", "cond-unknown-type",
            "unknown-key", "missing-key"} <= codes


# -- robots -------------------------------------------------------------------------------------
def _fetch_world(seed: int = 1) -> ScriptedWorld:
    return ScriptedWorld(arena=(8, 8), home=HomeArea.corner(1.0, arena=(8, 8)),
                         items={"near": (3.0, 3.2), "far": (4.5, 3.0), "aside": (2.0, 7.5)},
                         robots=[RobotSpec("r1", (2.0, 3.0)), RobotSpec("r2", (7.0, 7.0))],
                         seed=seed)


def test_a_robot_sets_a_variable_from_a_selection_and_moves_to_that_exact_object() -> None:
    """The documented example (docs/examples/fetch-*.yaml) on the kinematic
    backend: r1 remembers the farthest free item it sees and grasps that one,
    although another item is nearer all the way; r2's variables are its own."""
    rules = load_rules(ROOT / "docs" / "examples" / "fetch-rules.yaml")
    world = _fetch_world()
    team = Team.build(rules, world, seed=1)
    r1, r2 = team.members["r1"].ctx, team.members["r2"].ctx
    chosen: list[str | None] = []
    for _ in range(600):
        team.step()
        chosen.append(r1.variables["target"])
        if r1.variables["fetched"]:
            break
    assert r1.variables["target"] == "far"
    assert world.held_items().get("far") == "r1"
    assert "near" not in world.held_items()  # it passed the nearer item by
    # Chosen once and kept: never another object on the way.
    assert set(chosen) - {None} == {"far"}
    assert r1.variables["fetched"] == 1
    assert r2.variables["target"] != "far" and r2.variables is not r1.variables


def _context(robot_id: str) -> RobotContext:
    world = ScriptedWorld(robots=[RobotSpec(robot_id, (1.0, 1.0))], seed=0)
    return RobotContext(robot_id, world.robot(robot_id), FocusedMap(), np.random.default_rng(0))


SET_RULES = """
version: 1
kind: behaviours
variables:
  n: {kind: int, default: 0}
  target: {kind: id, default: none}
hlb:
  COUNT:
    tree:
      sequence:
        memory: false
        children:
          - {action: set, with: {var: n, value: "var.n + 1"}}
          - {action: set, with: {var: target, value: "me.id"}}
"""


@functools.cache
def _counting_rules() -> RuleSet:
    folder = Path(tempfile.mkdtemp(prefix="mapfocus-variables-"))
    (folder / "b.yaml").write_text(SET_RULES)
    (folder / "r.yaml").write_text("version: 1\nkind: rules\nimports: [b.yaml]\n"
                                   "focus: {enabled: false}\nselector:\n  initial: s\n"
                                   "  states:\n    s:\n      rules: [{run: COUNT}]\n")
    return load_rules(folder / "r.yaml")


def _brains(ids: list[str]) -> dict[str, Any]:
    return {rid: compile_robot(_counting_rules(), _context(rid)) for rid in ids}


@settings(max_examples=25, deadline=None)
@given(st.lists(st.sampled_from(["a", "b", "c"]), max_size=12))
def test_variables_of_one_robot_never_change_anothers(ticks: list[str]) -> None:
    """Robots compiled from the same rules each count their own ticks in their
    own variables: a tick of one robot never changes another robot's."""
    brains = _brains(["a", "b", "c"])
    for rid in ticks:
        brains[rid].step()
    for rid, brain in brains.items():
        assert brain.view.context.variables == {"n": ticks.count(rid),
                                                "target": rid if rid in ticks else None}


def test_a_condition_on_a_variable_is_evaluated_again_when_the_variable_changes() -> None:
    """Regression: a condition reading only a variable (no state, no object
    type) was kept forever by the condition leaf's memo, as if it read
    parameters only, so ``var.n > 0`` never became true."""
    brain = _brains(["a"])["a"]
    from mapfocus.robot.compiler import ConditionLeaf

    sink = Diagnostics()
    cond = compile_condition("var.n > 0", origin=Mark("t.yaml"), types=TYPES,
                             diagnostics=sink, variables={"n": "int"})
    assert cond is not None
    leaf = ConditionLeaf("n > 0?", cond, brain.view)
    assert leaf.update().name == "FAILURE"
    brain.view.context.variables["n"] = 1
    assert leaf.update().name == "SUCCESS"


# -- the actions themselves ---------------------------------------------------------------------
def _bound(text: str, ctx: RobotContext, result: str | None = None) -> Any:
    from mapfocus.lang.exprparams import BoundExpr, ExprValue, compile_expr
    from mapfocus.robot.compiler import RobotView

    sink = Diagnostics()
    cond = compile_expr(ExprValue(text, result=result), TYPES, {"target": "id", "goal": "point"},
                        diagnostics=sink)
    assert cond is not None, [d.format() for d in sink.items]
    return BoundExpr(cond, RobotView(ctx))


def _seen(ctx: RobotContext, *objs: WorldObject) -> None:
    for obj in objs:
        ctx.focused_map._insert(obj)


@pytest.mark.parametrize(("target", "status", "moving"), [
    ("var.target", "RUNNING", True),          # the object's id: where the map has it
    ("var.goal", "RUNNING", True),            # a point
    ("'ghost'", "FAILURE", False),            # an id my focused map does not hold
    ("none", "FAILURE", False),
    ("'msg'", "FAILURE", False),              # located EveryWhere: nowhere to go
])
def test_move_to_goes_to_an_id_or_a_point_and_fails_on_nothing(target: str, status: str,
                                                               moving: bool) -> None:
    from mapfocus.robot.actions import MoveTo

    ctx = _context("r1")
    _seen(ctx, WorldObject("far", "item", Point(4, 1)), WorldObject("msg", "item", EVERYWHERE))
    ctx.variables.update(target="far", goal=Point(1, 5))
    action = MoveTo("go", ctx, target=_bound(target, ctx, "place"))
    assert action.update().name == status
    world = ctx.adapter.world  # type: ignore[attr-defined]
    world.step()
    assert (world.position("r1") != Point(1.0, 1.0)) is moving


def test_go_to_goes_only_to_robots_and_succeeds_within_distance() -> None:
    from mapfocus.robot.actions import GoTo

    ctx = _context("r1")
    _seen(ctx, WorldObject("r2", "robot", Point(1.3, 1.0)), WorldObject("i1", "item", Point(3, 3)))
    assert GoTo("join", ctx, robot=_bound("'r2'", ctx, "id")).update().name == "SUCCESS"
    assert GoTo("join", ctx, robot=_bound("'r2'", ctx, "id"),
                distance=0.1).update().name == "RUNNING"
    assert GoTo("join", ctx, robot=_bound("'i1'", ctx, "id")).update().name == "FAILURE"


def test_set_stores_the_value_now_and_none_clears_it() -> None:
    from mapfocus.robot.actions import SetVariable

    ctx = _context("r1")
    _seen(ctx, WorldObject("b", "item", Point(2, 1)), WorldObject("a", "item", Point(5, 1)))
    SetVariable("pick", ctx, var="target", value=_bound("nearest item", ctx, "id")).update()
    assert ctx.variables["target"] == "b"
    SetVariable("clear", ctx, var="target", value=_bound("none", ctx, "id")).update()
    assert ctx.variables["target"] is None


_COORD = st.integers(-20, 20).map(lambda k: k / 4)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(_COORD, _COORD, st.booleans()), max_size=8),
       st.tuples(_COORD, _COORD))
def test_nearest_and_argmax_agree_with_a_brute_force_choice(
        rows: list[tuple[float, float, bool]], me: tuple[float, float]) -> None:
    objs = [WorldObject(f"i{k}", "item", Point(x, y),
                        attributes={"held_by": "r9"} if held else {})
            for k, (x, y, held) in enumerate(rows)]
    state = RobotState("r1", Point(*me))
    free = sorted((math.sqrt((x - me[0]) ** 2 + (y - me[1]) ** 2), f"i{k}")
                  for k, (x, y, held) in enumerate(rows) if not held)
    assert _value("nearest item where held_by == none", objs, state) == (
        free[0][1] if free else None)
    by_x = sorted((-x, f"i{k}") for k, (x, _, _) in enumerate(rows))
    assert _value("argmax(item, x)", objs, state) == (by_x[0][1] if by_x else None)
