"""The exact fast paths of the leaves (issue 12, point 3): each gives what the
path it replaces gave, and each kept value is dropped when what it depends on
changes.

- ``RobotContext.state``: one ``RobotState`` constructor instead of two
  ``dataclasses.replace``; the result equals the two-step one, and a subclass
  of ``RobotState`` still takes the general path (keeps its type).
- ``RobotView.objects``: the tuple is kept with the focused map and the
  type's version; an insert, update or delete of that type, or another map,
  gives the new objects.
- ``RobotBrain.commit_key``: the blackboard write of an unchanged decision is
  skipped; a changed decision, a cleared blackboard or a running activity
  stream writes again.
- ``Condition.test`` (``evaluate`` and ``truth`` inlined) and ``Ctx`` (the
  floats of my pose taken as they are): the same values and work counts as
  ``truth(evaluate(...))``, numpy's bools and non-float coordinates included.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import py_trees
import pytest

from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.lang.conditions import WorkCounter, compile_condition
from mapfocus.lang.conditions.evaluation import Ctx, MapView, OneObjectView
from mapfocus.lang.conditions.values import truth
from mapfocus.lang.rules import RuleSet, load_rules
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.objecttypes import ObjectType, TypeRegistry
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.actions import RobotContext
from mapfocus.robot.compiler import DECISION_KEY, RobotBrain, RobotView, compile_robot
from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def rules() -> RuleSet:
    return load_rules(ROOT / "rules" / "foraging.yaml")


@pytest.fixture(autouse=True)
def _clean_blackboard() -> Iterator[None]:
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.disable_activity_stream()
    py_trees.blackboard.Blackboard.clear()


class _Adapter:
    """The little of a robot adapter that ``RobotContext.state`` reads."""

    def __init__(self, state: RobotState) -> None:
        self.now_s, self.current = 0.0, state

    def now(self) -> float:
        return self.now_s

    def state(self) -> RobotState:
        return self.current


def _ctx(state: RobotState, fm: FocusedMap | None = None) -> RobotContext:
    return RobotContext(state.robot_id, _Adapter(state),  # type: ignore[arg-type]
                        fm if fm is not None else FocusedMap(), np.random.default_rng(0))


# -- RobotContext.state -----------------------------------------------------------------------
@pytest.mark.parametrize("partner", [None, "r2"])
@pytest.mark.parametrize("behaviour", [None, "GET-ITEM"])
@pytest.mark.parametrize("held", [None, "i1"])
def test_state_equals_the_two_step_path(partner: str | None, behaviour: str | None,
                                        held: str | None) -> None:
    base = RobotState("r1", Point(1.5, -2.0), heading=0.3, time=4.0, held_item=held,
                      partner="r9" if partner is None else None)
    ctx = _ctx(base)
    ctx.partner, ctx.behaviour = partner, behaviour
    got = ctx.state()
    want = base.with_partner(partner).running(behaviour)
    assert got == want and type(got) is RobotState
    assert (got.partner, got.behaviour, got.held_item, got.pose, got.time) == (
        partner, behaviour, held, Point(1.5, -2.0), 4.0)


def test_state_unchanged_is_the_adapters_own_object() -> None:
    base = RobotState("r1", Point(0.0, 0.0), partner="r2", behaviour="GET-ITEM")
    ctx = _ctx(base)
    ctx.partner, ctx.behaviour = "r2", "GET-ITEM"
    assert ctx.state() is base


@dataclass(frozen=True, slots=True)
class _TaggedState(RobotState):
    tag: str = "x"


def test_state_of_a_subclass_keeps_its_type_and_fields() -> None:
    base = _TaggedState("r1", Point(1.0, 1.0), tag="kept")
    ctx = _ctx(base)
    ctx.partner = "r3"
    got = ctx.state()
    assert isinstance(got, _TaggedState) and got.tag == "kept" and got.partner == "r3"


def test_state_follows_a_new_clock_reading_and_a_new_partner() -> None:
    ctx = _ctx(RobotState("r1", Point(0.0, 0.0)))
    adapter = ctx.adapter
    assert isinstance(adapter, _Adapter)
    first = ctx.state()
    adapter.current = RobotState("r1", Point(1.0, 0.0), time=0.1)
    assert ctx.state() is first            # same clock reading: kept
    adapter.now_s = 0.1
    assert ctx.state().pose == Point(1.0, 0.0)
    ctx.partner = "r4"                      # a new partner drops the kept state
    assert ctx.state().partner == "r4"


# -- RobotView.objects --------------------------------------------------------------------------
def test_view_objects_follow_every_write_of_their_type() -> None:
    fm = FocusedMap()
    view = RobotView(_ctx(RobotState("r1"), fm))
    assert view.objects("item") == ()
    fm._insert(WorldObject("i1", "item", Point(0.0, 0.0)))
    first = view.objects("item")
    assert [o.id for o in first] == ["i1"]
    assert view.objects("item") is first                     # nothing changed: kept
    fm._insert(WorldObject("r2", "robot", Point(1.0, 0.0)))  # another type: still kept
    assert view.objects("item") is first
    fm._insert(WorldObject("i2", "item", Point(2.0, 0.0)))
    assert [o.id for o in view.objects("item")] == ["i1", "i2"]
    fm._update(WorldObject("i1", "item", Point(5.0, 0.0)))
    assert view.objects("item")[0].location == Point(5.0, 0.0)
    fm._delete("i2")
    assert [o.id for o in view.objects("item")] == ["i1"]
    for _ in range(3):  # the kept tuple always equals a fresh read
        assert view.objects("item") == tuple(fm.of_type("item"))
        assert view.objects("robot") == tuple(fm.of_type("robot"))


def test_view_objects_follow_a_new_focused_map() -> None:
    fm = FocusedMap()
    fm._insert(WorldObject("i1", "item", Point(0.0, 0.0)))
    ctx = _ctx(RobotState("r1"), fm)
    view = RobotView(ctx)
    assert [o.id for o in view.objects("item")] == ["i1"]
    other = FocusedMap()  # the same type version (1), other objects
    other._insert(WorldObject("i9", "item", Point(0.0, 0.0)))
    ctx.focused_map = other
    assert [o.id for o in view.objects("item")] == ["i9"]


# -- RobotBrain.commit_key ----------------------------------------------------------------------
def _brain(rules: RuleSet) -> RobotBrain:
    world = ScriptedWorld(items={"i0": (2.0, 3.0)}, robots=[RobotSpec("r0", (1.0, 5.0))],
                          seed=3)
    ctx = RobotContext("r0", world.robot("r0"), FocusedMap(), np.random.default_rng(0))
    return compile_robot(rules, ctx)


def test_commit_key_writes_what_changes(rules: RuleSet) -> None:
    brain = _brain(rules)
    storage = py_trees.blackboard.Blackboard.storage
    name = f"/r0/{DECISION_KEY}"
    brain.commit_key("GET-ITEM")
    assert storage[name] == "GET-ITEM" and brain.cell.key == "GET-ITEM"
    brain.commit_key("GET-ITEM")  # unchanged: skipped, same state
    assert storage[name] == "GET-ITEM"
    brain.commit_key("BRING-ITEM-TO-HOME@leader")
    assert storage[name] == "BRING-ITEM-TO-HOME@leader"
    assert brain.view.context.behaviour == "BRING-ITEM-TO-HOME"
    del storage[name]  # someone cleared it: the same decision is written again
    brain.commit_key("BRING-ITEM-TO-HOME@leader")
    assert storage[name] == "BRING-ITEM-TO-HOME@leader"
    storage[name] = 7  # not a string: written again
    brain.commit_key("BRING-ITEM-TO-HOME@leader")
    assert storage[name] == "BRING-ITEM-TO-HOME@leader"
    brain.commit_key("")
    assert storage[name] == "" and brain.view.context.behaviour is None


def test_commit_key_records_every_write_while_a_stream_runs(rules: RuleSet) -> None:
    brain = _brain(rules)
    brain.commit_key("GET-ITEM")
    py_trees.blackboard.Blackboard.enable_activity_stream()
    stream = py_trees.blackboard.Blackboard.activity_stream
    assert stream is not None
    brain.commit_key("GET-ITEM")
    brain.commit_key("GET-ITEM")
    writes = [a for a in stream.data if a.key == f"/r0/{DECISION_KEY}"]
    assert len(writes) == 2


# -- Condition.test and Ctx ---------------------------------------------------------------------
_TYPES = TypeRegistry({"item": ObjectType("item")})


@pytest.mark.parametrize("text", ["any item where distance > 1.5", "count item > 2",
                                  "me.x > 1", "me.time > 3", "any item where age < 3",
                                  "me.holding == none",
                                  "(count item where distance < 2) + 1"])
@pytest.mark.parametrize("pose", [Point(0.0, 0.0), Point(2.5, -1.0)])
def test_test_is_truth_of_evaluate(text: str, pose: Point) -> None:
    sink = Diagnostics()
    expect = "number" if text.startswith("(") else "bool"
    cond = compile_condition(text, origin=Mark("a.yaml"), types=_TYPES, diagnostics=sink,
                             expect=expect)  # type: ignore[arg-type]
    assert cond is not None, sink.items
    row = [WorldObject(f"i{k}", "item", Point(k, 0)) for k in range(5)]
    view = MapView(row, RobotState("r1", pose, time=4.0))
    fast, slow = WorkCounter(), WorkCounter()
    assert cond.test(view, fast) == truth(cond.evaluate(view, slow))
    assert fast == slow


def test_numpy_bool_and_non_bools_through_test() -> None:
    sink = Diagnostics()
    cond = compile_condition("true", origin=Mark("a.yaml"), types=_TYPES, diagnostics=sink)
    assert cond is not None
    view = MapView([], RobotState("r1"))
    for value, want in ((True, True), (False, False), (None, False), (np.bool_(True), True),
                        (np.bool_(False), False), (1.0, False), ("true", False)):
        object.__setattr__(cond, "_fn", lambda c, o, u, v=value: v)
        assert cond.test(view) is want is truth(cond.evaluate(view))


def test_ctx_normalises_coordinates_that_are_not_floats() -> None:
    view = MapView([], RobotState("r1", Point(1, 2), time=3))  # ints, as a user may pass
    ctx = Ctx(view, None)
    assert (ctx.mx, ctx.my, ctx.time) == (1.0, 2.0, 3.0)
    assert all(type(v) is float for v in (ctx.mx, ctx.my, ctx.time))
    floats = Ctx(MapView([], RobotState("r1", Point(1.5, 2.5), time=3.5)), None)
    assert (floats.mx, floats.my, floats.time) == (1.5, 2.5, 3.5)


# -- OneObjectView (the Selector's game) --------------------------------------------------------
_GAME_TYPES = TypeRegistry({"item": ObjectType("item"), "robot": ObjectType("robot"),
                            "communication": ObjectType("communication")})


@pytest.mark.parametrize("text", [
    "kind == 'help_call' and age < 3", "age < 3", "distance < 2", "id == 'c1'",
    "any item where distance < 5", "count communication == 1", "count robot == 0",
    "me.x < x", "$radius == none", "var.n == none", "sender == 'r2'"])
@pytest.mark.parametrize("otype", ["communication", "robot", "item"])
def test_one_object_view_reads_as_a_map_view_of_that_object(text: str, otype: str) -> None:
    """A ``where``/``players`` filter, compiled as the game compiles it (``any
    TYPE where FILTER``), gives the same value and work over both views."""
    objs = [WorldObject("c1", "communication", Point(1.0, 2.0),
                        {"kind": "help_call", "sender": "r2"}, timestamp=1.0),
            WorldObject("c2", "communication", Point(4.0, 0.0), {"kind": "other"},
                        timestamp=3.5),
            WorldObject("r2", "robot", Point(0.5, 0.5), {"holding": None}),
            WorldObject("i1", "item", Point(3.0, 3.0))]
    state = RobotState("r1", Point(0.5, 1.0), time=4.0)
    sink = Diagnostics()
    cond = compile_condition(f"any {otype} where {text}", origin=Mark("a.yaml"),
                             types=_GAME_TYPES, diagnostics=sink, params={"radius": "number"},
                             variables={"n": "number"})
    if cond is None:  # a field this type lacks ('kind' of an item): nothing to compare
        assert sink.items
        return
    compared = 0
    for obj in objs:
        fast, slow = WorkCounter(), WorkCounter()
        got = cond.evaluate(OneObjectView(obj, state), fast)
        want = cond.evaluate(MapView([obj], state), slow)
        assert got == want and fast == slow
        compared += got is True
    assert otype != "communication" or text != "id == 'c1'" or compared == 1
