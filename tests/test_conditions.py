"""Tests of the condition language: the paper's examples, a golden corpus of
invalid conditions, semantics on odd data, work counting, and properties."""

from __future__ import annotations

import dataclasses
import functools
import io
import itertools
import math
import os
import tokenize as pytokenize
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import mapfocus.lang.conditions as conditions_module
from mapfocus.diagnostics import Diagnostic, Diagnostics, Mark
from mapfocus.errors import MapFocusError, RegistryError
from mapfocus.lang.conditions import (
    CODES,
    DEFAULT_FUNCTIONS,
    Condition,
    ConditionLimits,
    ConditionSyntaxError,
    FunctionRegistry,
    MapView,
    WorkCounter,
    compile_condition,
    parse,
)
from mapfocus.lang.yamlsource import MapNode, ScalarNode, SeqNode, load_yaml
from mapfocus.model.objecttypes import AttributeSpec, AttrKind, ObjectType, Placement, TypeRegistry
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Location, Point
from mapfocus.model.worldobject import WorldObject

CORPUS = Path(__file__).parent / "data" / "conditions"
INVALID = CORPUS / "invalid.yaml"
GOLDEN = CORPUS / "expected.txt"


def _type(name: str, placement: Placement = "any", **attrs: AttrKind) -> ObjectType:
    return ObjectType(name, {k: AttributeSpec(k, v) for k, v in attrs.items()}, placement)


def _types() -> TypeRegistry:
    """The paper's six types (as in builtin_types.yaml) plus test attributes."""
    reg = TypeRegistry()
    for otype in (
        _type("robot", "point", heading="float", behaviour="str", holding="id"),
        _type("item", "point", held_by="id"),
        _type("home", "point", radius="float", busy="bool", spot="point"),
        _type("obstacle", "point", radius="float", payload="any"),
        _type("intention", sender="id", addressee="id", concerns="id", kind="str"),
        _type("communication", "everywhere", sender="id", addressee="id", concerns="id",
              kind="str", message="str"),
    ):
        reg.add_object_type(otype)
    # A rule file adding an attribute to a built-in type, as the brief's example needs.
    reg.add_object_type(_type("communication", answered="bool"))
    return reg


TYPES = _types()
PARAMS = {"radius": "float", "home_x": "float", "home_y": "float", "target": "str"}
VARIABLES = {"fsa_state": "str", "flag": "bool", "level": "float"}
#: The fields of the message a protocol's transition received (``msg.``).
MESSAGE = {"utility": "float", "sender": "id", "call": "id"}


def compile_(text: str, sink: Diagnostics | None = None, **kw: Any) -> Condition | None:
    kw.setdefault("params", PARAMS)
    kw.setdefault("variables", VARIABLES)
    kw.setdefault("origin", Mark("t.yaml", 1, 1))
    return compile_condition(text, types=TYPES, diagnostics=sink or Diagnostics(), **kw)


def ok(text: str, **kw: Any) -> Condition:
    sink = Diagnostics()
    cond = compile_(text, sink, **kw)
    assert cond is not None, [d.format() for d in sink.items]
    assert sink.items == []
    return cond


def problems(text: str, **kw: Any) -> list[Diagnostic]:
    sink = Diagnostics()
    assert compile_(text, sink, **kw) is None
    assert sink.items, "a rejected condition must say why"
    return sink.items


def codes(text: str, **kw: Any) -> list[str]:
    return [d.code for d in problems(text, **kw)]


# -- a hand-made focused map: robot r1 at the origin, time 10 -------------------------------------
ME = RobotState("r1", Point(0.0, 0.0), heading=0.0, time=10.0, partner="r2")
I1 = WorldObject("i1", "item", Point(0.2, 0.1), timestamp=9.0, source="sensor:camera")
I2 = WorldObject("i2", "item", Point(5.0, 5.0), timestamp=2.0, source="robot:r2")
R2 = WorldObject("r2", "robot", Point(3.0, 0.0), {"heading": 1.0}, timestamp=9.5)
R3 = WorldObject("r3", "robot", Point(0.5, 0.5), timestamp=9.5)
HELP = WorldObject("m1", "communication", EVERYWHERE,
                   {"kind": "help", "addressee": "*", "sender": "r2"}, timestamp=8.0)
HOME = WorldObject("h", "home", Point(4.0, 4.0), {"radius": 1.0})
SCENE = (I1, I2, R2, R3, HELP, HOME)
SCENE_PARAMS = {"radius": 0.3, "home_x": 4.0, "home_y": 4.0}
SCENE_VARS = {"fsa_state": "searching"}


def view(objects: Sequence[WorldObject] = SCENE, state: RobotState = ME,
         params: dict[str, Any] | None = None, variables: dict[str, Any] | None = None
         ) -> MapView:
    return MapView(objects, state, SCENE_PARAMS if params is None else params,
                   SCENE_VARS if variables is None else variables)


def value(text: str, v: MapView | None = None) -> Any:
    return ok(text, expect=None).evaluate(v or view())


# == the examples of the brief, each on maps where it holds and where it does not ================
def test_an_item_within_reach() -> None:
    cond = ok("any item where distance < 0.3")
    assert cond.test(view())
    assert not cond.test(view([I2, R2]))
    assert not cond.test(view([]))


def test_i_hold_an_item() -> None:
    cond = ok("me.holding != none")
    assert not cond.test(view())
    assert cond.test(view(state=ME.holding("i1")))


def test_an_unanswered_broadcast_call_for_help() -> None:
    text = 'any communication where kind == "help" and addressee == "*" and not answered'
    cond = ok(text)
    assert cond.test(view())
    assert not cond.test(view([HELP.with_attributes(answered=True)]))
    assert cond.test(view([HELP.with_attributes(answered=False)]))
    assert not cond.test(view([HELP.with_attributes(kind="yes")]))
    assert not cond.test(view([HELP.with_attributes(addressee="r3")]))


def test_count_needs_parentheses_before_a_comparison() -> None:
    (d,) = problems("count robot where distance < 1.0 == 0")
    assert (d.code, d.mark.col) == ("cond-syntax", 34)
    assert d.hint is not None and "(count robot where distance < 1.0) == 0" in d.hint
    cond = ok("(count robot where distance < 1.0) == 0")
    assert not cond.test(view())  # r3 is 0.71 m away
    assert cond.test(view([R2, I1]))


def test_no_robot_near_home() -> None:
    cond = ok("not any robot where dist(x, y, $home_x, $home_y) < 1.5")
    assert cond.test(view())
    near_home = R2.moved_to(Point(4.5, 4.2))
    assert not cond.test(view([*SCENE, near_home]))


def test_my_partner_is_far() -> None:
    cond = ok("me.partner != none and any robot where id == me.partner and distance > 2.0")
    assert cond.test(view())  # r2 is 3 m away
    assert not cond.test(view(state=ME.with_partner("r3")))  # r3 is 0.71 m away
    assert not cond.test(view(state=ME.with_partner(None)))
    assert not cond.test(view([I1, R3]))


def test_age_and_everywhere() -> None:
    cond = ok("any communication where age < 5 and everywhere")
    assert cond.test(view())  # told 2 s ago
    assert not cond.test(view([HELP.replace(timestamp=1.0)]))
    assert value("min_distance communication") == math.inf
    assert ok("any robot where not everywhere and age == 0.5").test(view())


def test_min_distance_is_the_nearest_matching_object() -> None:
    assert value("min_distance item") == pytest.approx(math.hypot(0.2, 0.1))
    assert value("min_distance item where distance > 1") == pytest.approx(math.hypot(5, 5))
    assert value("min_distance item where id == \"nope\"") == math.inf
    assert ok("min_distance robot < 1.0").test(view())


def test_parameters_and_variables() -> None:
    cond = ok("any item where distance < $radius")
    assert cond.test(view())
    assert not cond.test(view(params={"radius": 0.1}))
    assert not cond.test(view(params={}))  # an unset parameter reads as none
    cond = ok('var.fsa_state == "searching"')
    assert cond.test(view())
    assert not cond.test(view(variables={"fsa_state": "homing"}))
    assert cond.params_used == frozenset() and cond.variables_used == {"fsa_state"}


def test_in_a_literal_list() -> None:
    cond = ok('any communication where kind in ["help", "yes"]')
    assert cond.test(view())
    assert not cond.test(view([HELP.with_attributes(kind="no")]))
    assert ok('any communication where kind not in ["no"]').test(view())
    assert ok("me.x in [-1, 0, inf]").test(view())


def test_outer_reaches_the_enclosing_candidate() -> None:
    cond = ok("any item where any robot where dist(x, y, outer.x, outer.y) < 0.6")
    assert cond.test(view())  # r3 is 0.5 m from i1
    assert not cond.test(view([I1, I2, R2]))
    assert cond.types_used == {"item", "robot"}


def test_where_reaches_to_the_end_of_the_expression() -> None:
    # `and` belongs to the clause, so the item must be both near and unheld.
    cond = ok("any item where distance < 0.3 and held_by == none")
    assert cond.test(view())
    assert not cond.test(view([I1.with_attributes(held_by="r2")]))
    assert ok("(any item where distance < 0.3) and me.holding == none").test(view())


def test_numbers_functions_and_precedence() -> None:
    assert value("1 + 2 * 3 - 4 / 2") == 5.0
    assert value("-2 * 3") == -6.0
    assert value("(1 + 2) * 3") == 9.0
    assert value("abs(-3) + max(1, 2, 3) + min(4, 5)") == 10.0
    assert value("sqrt(16) + hypot(3, 4) + floor(1.5) + ceil(1.5)") == 12.0
    assert value("clamp(5, 0, 1) + dist(0, 0, 3, 4)") == 6.0
    assert value("not true or true") is True  # (not true) or true
    assert value("not 1 == 2") is True  # not (1 == 2)
    assert value("true and false or true") is True
    assert value('startswith("robot:r2", "robot:")') is True
    assert isinstance(value("count item"), int)


# == semantics on odd data: never an exception ==================================================
def test_division_by_zero() -> None:
    assert value("1 / 0") == math.inf
    assert value("-1 / 0") == -math.inf
    assert math.isnan(value("0 / 0"))
    assert value("0 / 0 != 0 / 0") is True  # nan is not equal to itself
    assert value("1e308 * 10") == math.inf


def test_none_rules() -> None:
    empty = view(variables={})
    assert value("var.level < 1", empty) is False
    assert value("var.level >= 1", empty) is False
    assert value("var.level == none", empty) is True
    assert value("var.level != 1", empty) is True
    assert value("var.level + 1", empty) is None
    assert value("abs(var.level)", empty) is None
    assert value("var.flag", empty) is None
    assert ok("var.flag").test(empty) is False
    assert ok("not var.flag").test(empty) is True


def test_data_of_the_wrong_kind_reads_as_none() -> None:
    fast = R2.with_attributes(heading="fast")
    assert not ok("any robot where heading > 0").test(view([fast]))
    assert ok("any robot where heading == none").test(view([fast]))
    assert ok("any robot where heading == none").test(view([R3]))  # unset


def test_any_kind_attributes_compare_within_their_kind() -> None:
    def holds(text: str, payload: Any) -> bool:
        rock = WorldObject("o1", "obstacle", Point(1, 1), {"payload": payload})
        return ok(text).test(view([rock]))

    assert holds("any obstacle where payload == 1", 1)
    assert holds("any obstacle where payload == 1", np.float64(1.0))
    assert not holds("any obstacle where payload == 1", True)  # true is not 1
    assert not holds("any obstacle where payload == 1", "1")
    assert holds('any obstacle where payload == "1"', "1")
    assert holds("any obstacle where payload > 1e308", 10**400)
    assert not holds("any obstacle where payload < 2", [1, 2])
    assert holds("any obstacle where payload", np.bool_(True))
    assert not holds("any obstacle where payload", 1)  # only true is true
    assert holds("any obstacle where payload + 1 == none", "x")
    assert holds('any obstacle where payload in [1, "a"]', "a")


def test_everywhere_objects_have_no_coordinates() -> None:
    cond = ok("any communication where x == none and y == none and distance == inf")
    assert cond.test(view())


def test_odd_coordinates_and_timestamps() -> None:
    weird = [
        WorldObject("a", "item", Point(math.nan, 0.0)),
        WorldObject("b", "item", Point(10**400, 0)),
        WorldObject("c", "item", Point("x", 0)),  # type: ignore[arg-type]
        WorldObject("d", "item", Point(1, 1), timestamp="soon"),  # type: ignore[arg-type]
    ]
    v = view(weird)
    assert value("count item where distance < 1", v) == 0
    assert value("count item where distance == inf", v) == 1
    assert value("count item where x == none", v) == 1
    assert value("min_distance item where id == \"a\"", v) == math.inf  # nan is never nearest
    assert value('any item where id == "d" and age >= 0', v) is False  # age is nan
    assert value("count item where age == 10", v) == 3


def test_bool_attribute_unset_counts_as_false() -> None:
    assert ok("any communication where not answered").test(view())


def test_user_functions() -> None:
    reg = DEFAULT_FUNCTIONS.copy()

    @reg.register("boom", params=("number",), returns="number")
    def boom(x: float) -> float:
        raise ValueError("no")

    @reg.register("liar", params=(), returns="number")
    def liar() -> Any:
        return "not a number"

    @reg.register("shout", params=("str",), returns="str")
    def shout(s: str) -> str:
        return s.upper()

    assert value_with(reg, "boom(1) == none")
    assert value_with(reg, "liar() == none")
    assert value_with(reg, 'shout(me.id) == "R1"')
    assert "boom" not in DEFAULT_FUNCTIONS
    (d,) = problems("boom(1) == none")
    assert d.code == "cond-unknown-function"


def value_with(reg: FunctionRegistry, text: str) -> bool:
    cond = compile_condition(text, origin=Mark("t"), types=TYPES, functions=reg,
                             diagnostics=Diagnostics())
    assert cond is not None
    return cond.test(view())


def test_function_registry_refuses_bad_registrations() -> None:
    reg = FunctionRegistry()
    reg.register("f", params=("number",), returns="number")(abs)
    with pytest.raises(RegistryError):
        reg.register("f", params=("number",), returns="number")(abs)
    with pytest.raises(RegistryError):
        reg.register("and", params=("number",), returns="number")(abs)
    with pytest.raises(RegistryError):
        reg.register("g", params=("float",), returns="number")(abs)  # type: ignore[arg-type]
    with pytest.raises(RegistryError):
        reg.register("h", params=(), returns="number", variadic=True)(abs)
    assert {"abs", "min", "max", "sqrt", "dist"} <= set(DEFAULT_FUNCTIONS.names())
    fn = DEFAULT_FUNCTIONS.get("dist")
    assert fn is not None and fn.params == ("number",) * 4 and fn.doc


# == work counting ==============================================================================
ROW = [WorldObject(f"i{k}", "item", Point(float(k), 0.0)) for k in range(5)]


@pytest.mark.parametrize(("text", "objects"), [
    ("any item where distance > 2.5", 4),  # i0..i3 examined, i3 decides
    ("any item where distance > 9", 5),
    ("all item where distance < 9", 5),
    ("all item where distance < 1.5", 3),  # i2 is the first to fail
    ("(count item where distance > 2) > 0", 5),
    ("(min_distance item where distance > 2) < 9", 5),
    ("min_distance item < 9", 5),
    ("any item", 0),
    ("(count item) == 5", 0),
    ("all item", 0),
    ("any robot where any item where distance < 0", 2 + 2 * 5),
    ("me.x > 0 and any item where distance < 9", 0),  # `and` short-circuits
    ("me.x == 0 or any item", 0),
])
def test_work_is_counted_exactly(text: str, objects: int) -> None:
    counter = WorkCounter()
    ok(text).evaluate(view([*ROW, R2, R3]), counter)
    assert (counter.conditions, counter.objects) == (1, objects)


def test_work_accumulates_over_evaluations() -> None:
    counter = WorkCounter()
    cond = ok("any item where distance > 2.5")
    for _ in range(3):
        cond.test(view(ROW), counter)
    ok("me.x == 0").evaluate(view(ROW), counter)
    assert (counter.conditions, counter.objects) == (4, 12)
    cond.test(view(ROW))  # no counter: nothing charged, nothing breaks


# == the compiled object ========================================================================
def test_condition_is_frozen_and_describes_itself() -> None:
    cond = ok("any robot where distance < $radius and any item where held_by == outer.id")
    assert cond.text.startswith("any robot")
    assert cond.result_type == "bool"
    assert cond.types_used == {"robot", "item"}
    assert cond.params_used == {"radius"}
    with pytest.raises(dataclasses.FrozenInstanceError):
        cond.text = "x"  # type: ignore[misc]
    assert ok("count item", expect="number").result_type == "number"
    assert ok('me.behaviour', expect=None).result_type == "str"


def test_expect_number() -> None:
    (d,) = problems("me.x > 1", expect="number")
    assert d.code == "cond-type" and "must be a number" in d.message


def test_map_view_orders_objects_by_id() -> None:
    v = MapView([I2, R2, I1, R3], ME)
    assert [o.id for o in v.objects("item")] == ["i1", "i2"]
    assert [o.id for o in v.objects("robot")] == ["r2", "r3"]
    assert v.objects("home") == ()
    assert v.state is ME


def test_parse_raises_a_library_error() -> None:
    with pytest.raises(ConditionSyntaxError) as exc:
        parse("1 +")
    assert isinstance(exc.value, MapFocusError)


# == diagnostics: all at once, located, with hints =================================================
def test_all_static_problems_are_reported_at_once() -> None:
    items = problems("foo(1) > $nope and var.zz and any itme")
    assert [(d.code, d.mark.col) for d in items] == [
        ("cond-unknown-function", 1), ("cond-unknown-param", 10),
        ("cond-unknown-variable", 24), ("cond-unknown-type", 35)]


def test_unknown_type_does_not_cascade_into_its_where() -> None:
    assert codes("any itme where colour == 1 and distance < 1") == ["cond-unknown-type"]


@pytest.mark.parametrize(("text", "hint"), [
    ("any itme", "did you mean 'item'?"),
    ("any item where helb_by == none", "did you mean 'held_by'?"),
    ("me.partnr == none", "did you mean 'partner'?"),
    ("distance(1, 2, 3, 4) < 1", "did you mean 'dist'?"),
    ("dist2(1, 2, 3, 4) < 1", "did you mean 'dist'?"),
    ("$radus > 1", "did you mean 'radius'?"),
    ("var.fsa_stat == 'x'", "did you mean 'fsa_state'?"),
    ("me.x > 0 and tru", "did you mean 'true'?"),
    ("False", "write 'false' (keywords are lower case)"),
    ("radius > 1", "a parameter is written '$radius'"),
    ("flag", "a variable is written 'var.flag'"),
    ("abs > 1", "'abs' is a function: call it as abs(...)"),
    ("any item where any robot where held_by == none",
     "to use the enclosing item's 'held_by', write 'outer.held_by'"),
])
def test_did_you_mean(text: str, hint: str) -> None:
    assert hint in [d.hint for d in problems(text)]


def test_key_path_and_marks_follow_the_scalar() -> None:
    sink = Diagnostics()
    compile_condition("me.x == 'a'", origin=Mark("b.yaml", 7, 9), style="'", types=TYPES,
                      diagnostics=sink, key_path="selector.rules[0].when")
    (d,) = sink.items
    assert (d.mark.line, d.mark.col, d.key_path) == (7, 9 + 1 + 5, "selector.rules[0].when")


@pytest.mark.parametrize(("style", "text", "indent", "where"), [
    (None, "me.x == 'a'", None, (3, 10 + 5)),
    ('"', "me.x == 'a'", None, (3, 10 + 1 + 5)),
    ("'", "me.x == 'a'", None, (3, 10 + 1 + 5)),
    ('"', "me.x > 0 and\nme.x == 'a'", None, (4, 6)),  # an escaped newline
    ("|", "me.x > 0 and\n  me.x == 'a'\n", 6, (5, 6 + 1 + 7)),
    ("|", "me.x == 'a'\n", None, (4, 2 + 1 + 5)),
    (">", "me.x == 'a'", 4, (4, 4 + 1 + 5)),
])
def test_location_rule(style: str | None, text: str, indent: int | None,
                       where: tuple[int, int]) -> None:
    sink = Diagnostics()
    compile_condition(text, origin=Mark("b.yaml", 3, 10), style=style, types=TYPES,
                      diagnostics=sink, block_indent=indent)
    (d,) = sink.items
    assert (d.mark.line, d.mark.col) == where


# The scalar as the YAML loader keeps it (SourceSpan.text), and the value YAML read from it.
SOURCED = {
    "escaped quotes": ('"', r'"me.behaviour == \"a\" and me.hoding == none"',
                       'me.behaviour == "a" and me.hoding == none'),
    "hex escape": ('"', r'"me.behaviour == \"\x41\" and me.hoding == none"',
                   'me.behaviour == "A" and me.hoding == none'),
    "escaped newline": ('"', r'"me.x > 0 and\nme.hoding == none"',
                        "me.x > 0 and\nme.hoding == none"),
    "doubled quotes": ("'", "'me.behaviour == ''a'' and me.hoding == none'",
                       "me.behaviour == 'a' and me.hoding == none"),
}


@pytest.mark.parametrize(("style", "source", "text"), SOURCED.values(), ids=SOURCED.keys())
def test_location_from_the_source_counts_escapes(style: str, source: str, text: str) -> None:
    sink = Diagnostics()
    compile_condition(text, origin=Mark("b.yaml", 3, 10), style=style, source=source,
                      types=TYPES, diagnostics=sink)
    (d,) = sink.items
    assert (d.mark.line, d.mark.col) == (3, 10 + source.index("hoding"))


@pytest.mark.parametrize("source", [
    '"me.x > 0 and\n  me.hoding == none"',  # folded: the column counts along the value
    "'me.x > 0 and me.hoding == none'",  # not the source of a '"' scalar: no walk
    '"me.x > 0 and \\\n  me.hoding == none"',  # an escaped line break
])
def test_location_past_the_first_source_line_follows_the_documented_rule(source: str) -> None:
    sink = Diagnostics()
    text = "me.x > 0 and me.hoding == none"
    compile_condition(text, origin=Mark("b.yaml", 3, 10), style='"', source=source, types=TYPES,
                      diagnostics=sink)
    (d,) = sink.items
    assert (d.mark.line, d.mark.col) == (3, 10 + 1 + text.index("hoding"))


def test_too_long() -> None:
    text = "me.x > 0 or " * 200 + "true"
    assert codes(text) == ["cond-too-long"]
    assert codes("me.x > 0", limits=ConditionLimits(max_length=5)) == ["cond-too-long"]
    assert codes("x" * 100_000) == ["cond-too-long"]  # not even parsed


# == security and depth ===========================================================================
@pytest.mark.parametrize(("text", "code"), [
    ('__import__("os")', "cond-unknown-function"),
    ('__import__("os").system("ls")', "cond-syntax"),
    ("me.__class__", "cond-unknown-attribute"),
    ("me.__class__.__bases__", "cond-syntax"),
    ("().__class__", "cond-syntax"),
    ("x.y.z", "cond-syntax"),
    ("any item where id.__len__", "cond-syntax"),
    ('getattr(me, "__dict__")', "cond-syntax"),
    ("eval('1')", "cond-unknown-function"),
    ("exec('import os')", "cond-unknown-function"),
    ("open('/etc/passwd')", "cond-unknown-function"),
    ("[c for c in ()]", "cond-syntax"),
    ("lambda: 0", "cond-syntax"),
    ("me.x if true else 0", "cond-syntax"),
    ("a; b", "cond-syntax"),
    ("'\\x41'", "cond-syntax"),
    ("{1: 2}", "cond-syntax"),
    ("1 @ 2", "cond-syntax"),
    ("me.x > 0 # comment", "cond-syntax"),
    ("`id`", "cond-syntax"),
])
def test_python_is_not_reachable(text: str, code: str) -> None:
    assert codes(text)[0] == code


PACKAGE_MODULES = sorted(Path(conditions_module.__file__).parent.glob("*.py"))


def test_the_package_has_one_module_per_stage() -> None:
    # The scan below must see every module of the package, not only __init__.
    assert {p.stem for p in PACKAGE_MODULES} >= {
        "__init__", "lexer", "syntax", "parser", "checker", "compiler", "functions"}


@pytest.mark.parametrize("module", PACKAGE_MODULES, ids=[p.stem for p in PACKAGE_MODULES])
def test_the_package_never_runs_python_on_user_text(module: Path) -> None:
    source = module.read_text(encoding="utf-8")
    tokens = list(pytokenize.generate_tokens(io.StringIO(source).readline))
    banned = {"eval", "exec", "getattr", "__import__", "ast", "importlib"}
    for prev, tok in itertools.pairwise(tokens):
        if tok.type == pytokenize.NAME:
            assert tok.string not in banned, f"{module.name}:{tok.start[0]} uses {tok.string}"
            # The builtin compile(); methods named compile are fine.
            assert not (tok.string == "compile" and prev.string not in (".", "def")), tok.start


DEEP = {
    "parentheses": "(" * 5000 + "1" + ")" * 5000,
    "unclosed": "(" * 5000,
    "nots": "not " * 5000 + "true",
    "minuses": "-" * 5000 + "1 > 0",
    "quantifiers": "any item where " * 1000 + "true",
    "calls": "abs(" * 3000 + "1" + ")" * 3000 + " > 0",
    "sum": "1" + "+1" * 900 + " > 0",
    "brackets": "[" * 5000,
}


@pytest.mark.parametrize("text", DEEP.values(), ids=DEEP.keys())
def test_deep_nesting_is_a_diagnostic_not_a_crash(text: str) -> None:
    want = "cond-syntax" if text.startswith("[") else "cond-depth"  # '[' fails at once
    assert codes(text, limits=ConditionLimits(max_length=len(text))) == [want]
    assert want in codes(text)  # with the length limit too


def test_five_thousand_parentheses() -> None:
    assert "cond-depth" in codes("(" * 5000 + "1" + ")" * 5000)


def test_flat_boolean_chains_are_not_deep() -> None:
    cond = ok(" and ".join(["true"] * 200))
    assert cond.test(view())
    assert ok(" or ".join(["false"] * 200) + " or true").test(view())


def test_the_deepest_allowed_expression_evaluates() -> None:
    depth = ConditionLimits().max_depth
    text = "(" * (depth - 1) + "true" + ")" * (depth - 1)
    assert ok(text).test(view())
    text = "not " * (depth - 2) + "true"
    assert ok(text).test(view()) is (depth % 2 == 0)


# == the golden corpus ==========================================================================
@dataclasses.dataclass(frozen=True)
class Case:
    name: str
    text: str
    code: str
    at: int
    origin: Mark
    style: str | None
    block_indent: int | None


def corpus() -> list[Case]:
    sink = Diagnostics()
    root = load_yaml(INVALID.name, text=INVALID.read_bytes(), diagnostics=sink)
    assert isinstance(root, SeqNode), [d.format() for d in sink.items]
    cases = []
    for k, item in enumerate(root.items):
        assert isinstance(item, MapNode)
        expr, code, at, key = (item.get("expr"), item.get("code"), item.get("at"),
                               item.key_node("expr"))
        assert isinstance(expr, ScalarNode) and isinstance(code, ScalarNode)
        assert isinstance(at, ScalarNode) and isinstance(at.value, int) and key is not None
        # A block's lines are indented two more than its key, as in this file.
        indent = key.mark.col + 1 if expr.style in ("|", ">") else None
        cases.append(Case(f"{k + 1:02d}", str(expr.value), str(code.value), at.value,
                          expr.mark, expr.style, indent))
    long_text = "me.x > 0 or " * 200 + "true"
    cases.append(Case("long", long_text, "cond-too-long", 2001, Mark("generated", 1, 1), None,
                      None))
    return cases


CASES = corpus()


def diagnose(case: Case) -> list[Diagnostic]:
    sink = Diagnostics()
    assert compile_condition(case.text, origin=case.origin, style=case.style, types=TYPES,
                             params=PARAMS, variables=VARIABLES, message=MESSAGE,
                             diagnostics=sink, block_indent=case.block_indent) is None
    return sink.items


def expected_mark(case: Case) -> tuple[int, int]:
    """Where character ``at`` of the text is in the file, by the documented rule."""
    before = case.text[: case.at - 1]
    line_in_text = before.count("\n")
    col_in_line = len(before) - (before.rfind("\n") + 1)
    if case.block_indent is not None:
        return case.origin.line + 1 + line_in_text, case.block_indent + 1 + col_in_line
    quote = 1 if case.style in ("'", '"') else 0
    return case.origin.line, case.origin.col + quote + col_in_line


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_corpus_case(case: Case) -> None:
    items = diagnose(case)
    first = items[0]
    assert first.code == case.code
    assert (first.mark.line, first.mark.col) == expected_mark(case)
    assert all(d.code in CODES for d in items)


def test_corpus_is_large_and_covers_every_code() -> None:
    assert len(CASES) >= 40
    assert {c.code for c in CASES} == set(CODES)


def render(case: Case, lines: list[str]) -> list[str]:
    """The formatted diagnostics, each with its source line and a caret."""
    out = []
    for d in diagnose(case):
        out.append(d.format())
        if d.mark.path == INVALID.name:
            out.append("  | " + lines[d.mark.line - 1])
            out.append("  | " + " " * (d.mark.col - 1) + "^")
    return out


GOLDEN_HEADER = [
    "# Diagnostics of tests/data/conditions/invalid.yaml, with a caret under each position;",
    "# regenerate: MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_conditions.py -k golden",
]


@functools.cache
def golden_text() -> str:
    lines = INVALID.read_text(encoding="utf-8").splitlines()
    body = [line for case in CASES for line in render(case, lines)]
    return "\n".join(GOLDEN_HEADER + body) + "\n"


def test_golden_diagnostics() -> None:
    if os.environ.get("MAPFOCUS_UPDATE_GOLDEN") == "1":
        GOLDEN.write_text(golden_text(), encoding="utf-8")
    assert GOLDEN.read_text(encoding="utf-8") == golden_text()


# == properties ===================================================================================
FRAGMENTS = [
    "any ", "all ", "count ", "min_distance ", " where ", "item", "robot", "communication",
    " and ", " or ", "not ", " in ", "[", "]", "(", ")", ",", ".", "me", "var", "outer", "$radius",
    "distance", "x", "kind", '"help"', "'*'", "0.3", "1e9", "inf", "none", "true", " < ", " == ",
    " != ", " + ", " - ", " * ", " / ", "-", "abs", "dist", "min", "__class__", "\\", '"', "'",
    "\n", " ",
]
RANDOM_TEXT = st.one_of(
    st.text(max_size=300),
    st.lists(st.sampled_from(FRAGMENTS), max_size=60).map("".join),
)


@given(RANDOM_TEXT)
def test_any_text_gives_a_condition_or_diagnostics(text: str) -> None:
    sink = Diagnostics()
    cond = compile_(text, sink, expect=None)
    if cond is None:
        assert sink.items
        assert all(d.code in CODES and d.mark.line >= 1 and d.mark.col >= 1
                   for d in sink.items)
    else:
        assert sink.items == []
        cond.evaluate(view())


# -- a grammar of well-typed expressions ---------------------------------------------------------
Scope = tuple[str, ...]
TYPE_NAMES = sorted(TYPES.object_types)
TOP: dict[str, list[str]] = {
    "number": ["me.x", "me.y", "me.time", "me.heading", "$radius", "$home_x", "var.level"],
    "bool": ["true", "false", "var.flag", "(any item)", "(all robot)"],
    "str": ["me.id", "me.holding", "me.partner", "me.behaviour", "var.fsa_state", "$target"],
}
FIELDS: dict[str, list[str]] = {
    "number": ["distance", "age", "x", "y", "z"],
    "bool": ["everywhere"],
    "str": ["id", "type", "source"],
}
KIND_OF = {"float": "number", "any": "number", "bool": "bool", "str": "str", "id": "str"}
NULLABLE_STR = ["me.holding", "me.partner", "me.behaviour", "var.fsa_state", "$target"]
NULLABLE_TOP = ["me.holding", "me.partner", "me.behaviour", "var.level", "var.flag", "$radius"]


def attributes(kind: str, type_name: str) -> list[str]:
    spec = TYPES.object_types[type_name].attributes.values()
    return [a.name for a in spec if KIND_OF.get(a.kind) == kind]


def leaves(kind: str, scope: Scope) -> list[str]:
    out = list(TOP[kind])
    if scope:
        out += FIELDS[kind] + attributes(kind, scope[-1])
    if len(scope) > 1:
        out += [f"outer.{n}" for n in FIELDS[kind] + attributes(kind, scope[-2])]
    return out


def number_literal(x: float) -> str:
    text = "inf" if math.isinf(x) else repr(abs(x))
    return f"(-{text})" if math.copysign(1.0, x) < 0 else text


def string_literal(s: str) -> str:
    escaped = s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n").replace("\t", "\\t")
    return f'"{escaped}"'


LITERALS: dict[str, st.SearchStrategy[str]] = {
    "number": st.floats(allow_nan=False).map(number_literal) | st.integers(0, 9).map(str),
    "bool": st.sampled_from(["true", "false"]),
    "str": st.sampled_from(["help", "r1", "r2", "*", "i1"]).map(string_literal)
    | st.text(max_size=4).map(string_literal),
}


@functools.cache  # strategies are immutable; building them anew per draw is slow
def expr(kind: str, depth: int, scope: Scope = ()) -> st.SearchStrategy[str]:
    base = st.sampled_from(leaves(kind, scope)) | LITERALS[kind]
    if depth == 0:
        return base

    def sub(k: str, s: Scope = scope) -> st.SearchStrategy[str]:
        return st.deferred(lambda: expr(k, depth - 1, s))

    return st.one_of(base, *COMPOSITES[kind](sub, scope))


def fmt(pattern: str) -> Callable[[tuple[str, ...]], str]:
    return lambda parts: pattern.format(*parts)


def quantified(form: str, sub: Any, scope: Scope) -> st.SearchStrategy[str]:
    return st.sampled_from(TYPE_NAMES).flatmap(
        lambda t: sub("bool", (*scope, t)).map(lambda body: form.format(t=t, body=body)))


def number_forms(sub: Any, scope: Scope) -> list[st.SearchStrategy[str]]:
    n = functools.partial(sub, "number")
    return [
        st.tuples(n(), st.sampled_from("+-*/"), n()).map(fmt("({} {} {})")),
        n().map("(-{})".format),
        st.tuples(st.sampled_from(["abs", "sqrt", "floor", "ceil"]), n()).map(fmt("{}({})")),
        st.tuples(n(), n()).map(fmt("min({}, {})")),
        st.tuples(n(), n(), n()).map(fmt("max({}, {}, {})")),
        st.tuples(n(), n(), n(), n()).map(fmt("dist({}, {}, {}, {})")),
        st.tuples(n(), n(), n()).map(fmt("clamp({}, {}, {})")),
        st.sampled_from(TYPE_NAMES).map("(count {})".format),
        quantified("(count {t} where {body})", sub, scope),
        quantified("(min_distance {t} where {body})", sub, scope),
    ]


def bool_forms(sub: Any, scope: Scope) -> list[st.SearchStrategy[str]]:
    n, b, s = (functools.partial(sub, k) for k in ("number", "bool", "str"))
    nullable = st.sampled_from(NULLABLE_TOP + (["x", "y"] if scope else []))
    return [
        st.tuples(n(), st.sampled_from(["<", "<=", ">", ">=", "==", "!="]), n())
        .map(fmt("({} {} {})")),
        st.tuples(s(), st.sampled_from(["==", "!=", "<"]), s()).map(fmt("({} {} {})")),
        st.tuples(b(), st.sampled_from(["and", "or", "=="]), b()).map(fmt("({} {} {})")),
        b().map("(not {})".format),
        nullable.map("({} == none)".format),
        s().map('({} in ["help", "r1"])'.format),
        st.sampled_from(NULLABLE_STR).map('({} in ["help", none])'.format),
        n().map("({} not in [1, -2.5, inf])".format),
        st.tuples(s(), s()).map(fmt("startswith({}, {})")),
        quantified("(any {t} where {body})", sub, scope),
        quantified("(all {t} where {body})", sub, scope),
    ]


def str_forms(sub: Any, scope: Scope) -> list[st.SearchStrategy[str]]:
    return []


COMPOSITES: dict[str, Callable[[Any, Scope], list[st.SearchStrategy[str]]]] = {
    "number": number_forms, "bool": bool_forms, "str": str_forms,
}

# -- random focused maps, with data of the wrong kind mixed in -----------------------------------
JUNK = st.one_of(
    st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=3),
    st.lists(st.floats(), max_size=3).map(tuple), st.just(np.float64(2.5)),
    st.just(np.bool_(True)), st.just(np.int64(7)), st.dictionaries(st.text(max_size=2),
                                                                    st.integers(), max_size=2),
)
NAMES = st.sampled_from(["r1", "r2", "i1", "i2", "help", "*", "yes"])
GOOD: dict[str, st.SearchStrategy[Any]] = {
    "str": NAMES, "id": NAMES, "float": st.floats(-10, 10), "bool": st.booleans(),
    "point": st.tuples(st.floats(-5, 5), st.floats(-5, 5)), "any": JUNK,
}
COORD = st.floats(-10, 10) | st.floats() | st.integers() | st.just("x")
LOCATIONS: st.SearchStrategy[Location] = st.one_of(
    st.just(EVERYWHERE), st.builds(Point, COORD, COORD, st.floats(-1, 1)))


@st.composite
def world_objects(draw: st.DrawFn) -> WorldObject:
    tname = draw(st.sampled_from(TYPE_NAMES))
    attrs = {}
    for spec in TYPES.object_types[tname].attributes.values():
        if draw(st.booleans()):
            attrs[spec.name] = draw(GOOD[spec.kind] | JUNK)
    stamp = draw(st.floats(-5, 15) | JUNK)
    return WorldObject(draw(NAMES), tname, draw(LOCATIONS), attrs, stamp,
                       draw(st.sampled_from(["sensor:camera", "robot:r2", ""])))


@st.composite
def maps(draw: st.DrawFn) -> MapView:
    objects = draw(st.lists(world_objects(), max_size=8))
    pose = Point(draw(st.floats(-5, 5) | st.floats()), draw(st.floats(-5, 5)))
    state = RobotState(draw(NAMES), pose, draw(st.floats()), draw(st.floats(-5, 15)),
                       draw(st.none() | NAMES | JUNK), draw(st.none() | NAMES),
                       draw(st.none() | NAMES))
    params = {p: draw(JUNK | st.floats(-3, 3) | NAMES) for p in PARAMS if draw(st.booleans())}
    variables = {v: draw(JUNK | NAMES) for v in VARIABLES if draw(st.booleans())}
    return MapView(objects, state, params, variables)


def conforms(kind: str, v: Any) -> bool:
    if v is None:
        return True
    if kind == "number":
        return isinstance(v, float | int) and not isinstance(v, bool)
    return isinstance(v, bool if kind == "bool" else str)


@given(st.sampled_from(["bool", "number", "str"]).flatmap(
    lambda k: st.tuples(st.just(k), expr(k, 3))), maps())
def test_well_typed_expressions_evaluate_on_any_map(kt: tuple[str, str], v: MapView) -> None:
    kind, text = kt
    assume(len(text) <= ConditionLimits().max_length)
    cond = ok(text, expect=None)
    result = cond.evaluate(v)
    assert conforms(kind, result), (text, result)
    assert cond.test(v) in (True, False)


@given(st.sampled_from(TYPE_NAMES).flatmap(
    lambda t: st.tuples(st.just(t), expr("bool", 2, (t,)))), maps())
def test_quantifier_identities(tb: tuple[str, str], v: MapView) -> None:
    t, body = tb
    assume(len(body) <= 400)
    some = ok(f"any {t} where ({body})").test(v)
    assert some == ok(f"(count {t} where ({body})) > 0").test(v)
    assert (not some) == ok(f"all {t} where not ({body})").test(v)
    assert ok(f"not any {t} where ({body})").test(v) == (not some)


# -- a tiny independent reference for expressions without quantifiers ---------------------------
Tree = tuple[Any, ...]


def ref_div(a: float, b: float) -> float:
    if b != 0:
        return a / b
    if math.isnan(a) or a == 0:
        return math.nan
    return math.copysign(math.inf, a) * math.copysign(1.0, b)


def ref_pick(f: Callable[..., float], *xs: float) -> float:
    return math.nan if any(math.isnan(x) for x in xs) else f(xs)


REF_OPS: dict[str, Callable[..., Any]] = {
    "+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b, "/": ref_div,
    "<": lambda a, b: a < b, "<=": lambda a, b: a <= b, ">": lambda a, b: a > b,
    ">=": lambda a, b: a >= b, "==": lambda a, b: a == b, "!=": lambda a, b: a != b,
    "and": lambda a, b: a and b, "or": lambda a, b: a or b,
}
REF_FUNCS: dict[str, Callable[..., float]] = {
    "abs": abs, "sqrt": lambda x: math.nan if not x >= 0 else math.sqrt(x),
    "min": lambda a, b: ref_pick(min, a, b), "max": lambda a, b: ref_pick(max, a, b),
}


def ref_eval(tree: Tree) -> Any:
    head = tree[0]
    if head == "lit":
        return tree[1]
    if head == "neg":
        return -ref_eval(tree[1])
    if head == "not":
        return not ref_eval(tree[1])
    if head in REF_FUNCS:
        return REF_FUNCS[head](*(ref_eval(t) for t in tree[1:]))
    return REF_OPS[head](ref_eval(tree[1]), ref_eval(tree[2]))


def ref_text(tree: Tree) -> str:
    head = tree[0]
    if head == "lit":
        v = tree[1]
        return ("true" if v else "false") if isinstance(v, bool) else number_literal(v)
    if head == "neg":
        return f"(-{ref_text(tree[1])})"
    if head == "not":
        return f"(not {ref_text(tree[1])})"
    if head in REF_FUNCS:
        return f"{head}({', '.join(ref_text(t) for t in tree[1:])})"
    return f"({ref_text(tree[1])} {head} {ref_text(tree[2])})"


NUM_TREES: st.SearchStrategy[Tree] = st.recursive(
    st.floats(allow_nan=False).map(lambda x: ("lit", x)),
    lambda n: st.one_of(
        st.tuples(st.sampled_from(["+", "-", "*", "/"]), n, n),
        st.tuples(st.just("neg"), n),
        st.tuples(st.sampled_from(["abs", "sqrt"]), n),
        st.tuples(st.sampled_from(["min", "max"]), n, n),
    ),
    max_leaves=12,
)
BOOL_TREES: st.SearchStrategy[Tree] = st.recursive(
    st.booleans().map(lambda b: ("lit", b))
    | st.tuples(st.sampled_from(["<", "<=", ">", ">=", "==", "!="]), NUM_TREES, NUM_TREES),
    lambda b: st.one_of(
        st.tuples(st.sampled_from(["and", "or", "==", "!="]), b, b),
        st.tuples(st.just("not"), b),
    ),
    max_leaves=8,
)


def same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return type(a) is type(b) and a == b


@given(NUM_TREES | BOOL_TREES)
def test_evaluator_agrees_with_a_reference(tree: Tree) -> None:
    text = ref_text(tree)
    assume(len(text) <= ConditionLimits().max_length)
    got = ok(text, expect=None).evaluate(view([]))
    want = ref_eval(tree)
    assert same(float(got) if isinstance(want, float) else got, want), (text, got, want)
