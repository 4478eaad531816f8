"""Regression tests for three bugs left over from issue 11.

Each failed before its fix:

1. ``set`` stored the condition language's floats in ``int`` variables
   (``var.n + 1`` gave ``1.0``) and its 3-tuples in ``point`` variables;
2. a shipped file's relative ``$schema`` comment broke, silently, once the
   file was copied elsewhere, and ``mapfocus schema`` could only print;
3. ``mapfocus primitives`` left out the locality metrics and the message
   kinds, and no reference page was generated from it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mapfocus.diagnostics import Diagnostics
from mapfocus.errors import ConfigError
from mapfocus.lang.exprparams import BoundExpr, ExprValue, compile_expr
from mapfocus.lang.rules import load_rules_text
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.objecttypes import AttributeSpec, ObjectType, TypeRegistry
from mapfocus.model.space import Point
from mapfocus.robot.actions import RobotContext, SetVariable
from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

ROOT = Path(__file__).resolve().parents[1]


# -- 1. set stores a value of the variable's kind --------------------------------------------
TYPES = TypeRegistry({"item": ObjectType("item", {"weight": AttributeSpec("weight", "float")}),
                      "robot": ObjectType("robot")})
KINDS = {"n": "int", "f": "float", "b": "bool", "target": "id", "label": "str", "goal": "point"}


def _context() -> RobotContext:
    world = ScriptedWorld(robots=[RobotSpec("r1", (1.0, 2.0))], seed=0)
    ctx = RobotContext("r1", world.robot("r1"), FocusedMap(), np.random.default_rng(0))
    ctx.variables.update({"n": 0, "f": 0.0, "b": False, "target": None, "label": None,
                          "goal": None})
    return ctx


def _set(ctx: RobotContext, var: str, text: str) -> str:
    """Run ``{action: set, with: {var: VAR, value: TEXT}}`` once, as a compiled
    robot does (the expression compiled against the variable's kind)."""
    from mapfocus.robot.compiler import RobotView

    sink = Diagnostics()
    cond = compile_expr(ExprValue(text, result=KINDS[var]), TYPES, KINDS, diagnostics=sink)
    assert cond is not None, [d.format() for d in sink.items]
    return SetVariable("set", ctx, var=var, value=BoundExpr(cond, RobotView(ctx))).update().name


def test_set_keeps_an_int_variable_an_int() -> None:
    ctx = _context()
    for _ in range(3):
        assert _set(ctx, "n", "var.n + 1") == "SUCCESS"
    assert ctx.variables["n"] == 3 and type(ctx.variables["n"]) is int
    assert _set(ctx, "n", "var.n * 2 - 1") == "SUCCESS"
    assert ctx.variables["n"] == 5 and type(ctx.variables["n"]) is int
    assert _set(ctx, "n", "count item") == "SUCCESS"
    assert ctx.variables["n"] == 0 and type(ctx.variables["n"]) is int
    assert _set(ctx, "n", "floor(me.x / 0.3)") == "SUCCESS"  # 1.0 / 0.3 = 3.33...: 3
    assert ctx.variables["n"] == 3 and type(ctx.variables["n"]) is int
    assert _set(ctx, "n", "none") == "SUCCESS" and ctx.variables["n"] is None


@pytest.mark.parametrize("text", ["var.n / 2", "me.x / 0.3", "var.n / 0", "0 / 0 + var.n"])
def test_a_value_that_is_not_whole_fails_and_leaves_an_int_variable_as_it_was(
        text: str) -> None:
    """The runtime rule (docs/authoring.md): never rounded, never stored."""
    ctx = _context()
    ctx.variables["n"] = 7
    assert _set(ctx, "n", text) == "FAILURE"
    assert ctx.variables["n"] == 7 and type(ctx.variables["n"]) is int


def test_set_keeps_float_bool_id_str_and_point_variables_of_their_kind() -> None:
    ctx = _context()
    assert _set(ctx, "f", "count item + 2") == "SUCCESS"
    assert ctx.variables["f"] == 2.0 and type(ctx.variables["f"]) is float
    assert _set(ctx, "b", "me.holding == none") == "SUCCESS"
    assert ctx.variables["b"] is True
    assert _set(ctx, "target", "me.id") == "SUCCESS" and ctx.variables["target"] == "r1"
    assert _set(ctx, "label", "'north'") == "SUCCESS" and ctx.variables["label"] == "north"
    assert _set(ctx, "goal", "point(me.x + 1, me.y)") == "SUCCESS"
    goal = ctx.variables["goal"]
    assert isinstance(goal, Point) and goal == Point(2.0, 2.0)  # as its default would be
    assert _set(ctx, "goal", "point(me.x / 0, me.y)") == "FAILURE"  # no point at inf
    assert ctx.variables["goal"] == Point(2.0, 2.0)


def test_stored_value_is_the_one_rule_for_every_kind() -> None:
    from mapfocus.lang.variables import stored_value

    assert stored_value("int", 4.0) == 4 and type(stored_value("int", 4.0)) is int
    assert stored_value("float", 3) == 3.0 and type(stored_value("float", 3)) is float
    assert stored_value("point", (1.0, 2.0, 0.0)) == Point(1, 2)
    for kind in ("int", "float", "bool", "id", "str", "point"):
        assert stored_value(kind, None) is None  # none clears every kind
    for kind, bad in [("int", 2.5), ("int", math.inf), ("int", math.nan), ("int", True),
                      ("float", True), ("float", "1"), ("bool", 1), ("id", 3),
                      ("str", 3.0), ("point", (1.0, math.nan)), ("point", 3.0)]:
        with pytest.raises(ValueError):
            stored_value(kind, bad)


def _set_rules(value: str, kind: str = "int") -> str:
    return ("version: 1\nkind: behaviours\n"
            f"variables:\n  n: {{kind: {kind}, default: 0}}\n"
            f"llb:\n  Bump:\n    action: set\n    with: {{var: n, value: \"{value}\"}}\n")


@pytest.mark.parametrize(("value", "col"), [
    ("0.5", 28), ("var.n + 0.5", 36), ("-(var.n - 2.25)", 38), ("1 + inf", 32),
    ("count item - 0.1", 41)])
def test_a_value_that_is_never_whole_is_a_static_error_for_an_int(value: str, col: int) -> None:
    with pytest.raises(ConfigError) as caught:
        load_rules_text(_set_rules(value), "b.yaml")
    found = [(d.code, d.mark.line, d.mark.col) for d in caught.value.diagnostics]
    assert found == [("expr-not-whole", 8, col)]
    assert "floor(" in (caught.value.diagnostics[0].hint or "")


@pytest.mark.parametrize("value", ["var.n + 1", "var.n / 2", "me.x", "0.5 + 0.5", "floor(me.x)"])
def test_values_that_may_be_whole_are_left_to_the_runtime_rule(value: str) -> None:
    load_rules_text(_set_rules(value), "b.yaml")


def test_a_float_variable_takes_a_fraction() -> None:
    load_rules_text(_set_rules("var.n + 0.5", kind="float"), "b.yaml")


# -- 2. $schema comments that name no file ---------------------------------------------------
def _schema_warnings(path: Path) -> list[str]:
    from mapfocus.lang.validate import validate_paths

    report = validate_paths([str(path)])
    assert report.ok, [d.format() for d in report.errors]  # a warning never fails validate
    return [d.format() for d in report.diagnostics if d.code == "schema-comment"]


def test_schema_out_writes_what_schema_prints(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    from mapfocus.cli import main

    assert main(["schema", "behaviours"]) == 0
    printed = capsys.readouterr().out
    out = tmp_path / "editor" / "schemas" / "behaviours.json"  # folders made as needed
    assert main(["schema", "behaviours", "--out", str(out)]) == 0
    assert out.read_text() == printed  # byte for byte (schemas/KIND.json is made so)
    assert capsys.readouterr().out.strip() == f"wrote {out} (the JSON Schema of behaviours files)"


def test_a_copied_file_whose_schema_comment_names_no_file_gets_a_located_warning(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    from mapfocus.cli import main

    monkeypatch.chdir(tmp_path)
    Path("mine").mkdir()
    Path("mine/focus.yaml").write_text((ROOT / "rules" / "focus.yaml").read_text())
    assert _schema_warnings(Path("mine/focus.yaml")) == [
        "mine/focus.yaml:1:33: warning[schema-comment]: the $schema comment names "
        "'../schemas/rules.json', which does not exist from this file's folder (editors "
        "check nothing); write the schema there with 'mapfocus schema rules --out "
        "schemas/rules.json', or point the comment at a schema file that exists"]
    assert main(["validate", "mine"]) == 0  # warned, and valid
    assert "warning[schema-comment]" in capsys.readouterr().out
    # The hinted command, run where validate ran, puts the schema where the comment says.
    assert main(["schema", "rules", "--out", "schemas/rules.json"]) == 0
    assert _schema_warnings(Path("mine/focus.yaml")) == []


@pytest.mark.parametrize(("comment", "warned"), [
    ("https://example.org/schemas/rules.json", False),   # a URL: not checked (no network)
    ("{root}/schemas/rules.json", False),                # an absolute path that exists
    ("file://{root}/schemas/rules.json", False),
    ("file://{root}/schemas/ruls.json", True),
    ("/nowhere/rules.json", True),
    ("rules.json", True),
])
def test_schema_comments_are_checked_where_they_name_a_file(tmp_path: Path, comment: str,
                                                            warned: bool) -> None:
    path = tmp_path / "r.yaml"
    path.write_text(f"# yaml-language-server: $schema={comment.format(root=ROOT)}\n"
                    "version: 1\nkind: rules\n")
    assert bool(_schema_warnings(path)) is warned


def test_shipped_files_schema_comments_all_name_existing_files() -> None:
    from mapfocus.lang.validate import check_schema_comment, yaml_files

    sink = Diagnostics()
    files = [f for folder in ("rules", "behaviours", "scenarios", "docs/examples")
             for f in yaml_files(str(ROOT / folder))]
    for path in files:
        check_schema_comment(path, sink)
    assert len(files) > 10 and [d.format() for d in sink.items] == []
