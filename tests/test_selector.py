"""The Selector: FSA transitions, winner-take-all rules, decisions apart from
ticking with the work they counted, and the game of ``choose:``."""

from __future__ import annotations

from pathlib import Path

import pytest

from mapfocus.lang.conditions import MapView, WorkCounter
from mapfocus.lang.rules import RuleSet, load_rules
from mapfocus.lang.selector import SelectorFSA
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import EVERYWHERE, Point
from mapfocus.model.worldobject import WorldObject

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def rules() -> RuleSet:
    return load_rules(ROOT / "rules" / "foraging.yaml")


def _call(sender: str, at: tuple[float, float], t: float = 0.0) -> WorldObject:
    return WorldObject(f"msg:{sender}#1", "communication", EVERYWHERE,
                       {"kind": "help_call", "sender": sender, "addressee": "*",
                        "call": f"{sender}/1", "position": at}, timestamp=t)


def _selector(rules: RuleSet) -> SelectorFSA:
    assert rules.selector is not None
    return SelectorFSA(rules.selector, counter_factory=WorkCounter)


def test_transitions_fire_before_rules_and_count_work(rules: RuleSet) -> None:
    sel = _selector(rules)
    me = RobotState("r1", Point(2, 2), time=1.0)
    d = sel.decide(MapView([], me))
    assert (d.state, d.key, d.fired) == ("searching", "GET-ITEM", None)
    assert d.work_conditions == 3 and d.work_choices == 0  # holding, partnered, help_called
    d = sel.decide(MapView([], me.holding("i-3")))
    assert (d.state, d.key, d.fired) == ("carrying", "BRING-ITEM-TO-HOME@leader",
                                         "searching -> carrying")
    d = sel.decide(MapView([], me))
    assert (d.state, d.key) == ("searching", "GET-ITEM")


def test_the_game_gives_a_call_to_the_closest_mate_only(rules: RuleSet) -> None:
    call = _call("r9", (5.0, 5.0), t=1.0)
    near = RobotState("r1", Point(4.5, 5.0), time=2.0)
    far = RobotState("r2", Point(1.0, 1.0), time=2.0)
    seen_by_far = [call, WorldObject("r1", "robot", Point(4.5, 5.0))]
    seen_by_near = [call, WorldObject("r2", "robot", Point(1.0, 1.0))]
    d_near = _selector(rules).decide(MapView(seen_by_near, near))
    d_far = _selector(rules).decide(MapView(seen_by_far, far))
    assert (d_near.key, d_near.choice) == ("BRING-ITEM-TO-HOME@supporter", call.id)
    assert (d_far.key, d_far.choice) == ("GET-ITEM", None)  # it knows r1 is closer
    assert d_near.work_choices > 0 and d_far.work_choices > 0
    # the game's work grows with the mates reasoned about: focus shrinks it
    crowd = seen_by_near + [WorldObject(f"m{k}", "robot", Point(9, k / 2)) for k in range(12)]
    d_crowd = _selector(rules).decide(MapView(crowd, near))
    assert d_crowd.work_choices > d_near.work_choices
    assert d_crowd.work == d_crowd.work_conditions + d_crowd.work_objects + d_crowd.work_choices


def test_ties_break_by_robot_id(rules: RuleSet) -> None:
    call = _call("r9", (5.0, 5.0), t=1.0)
    a = RobotState("r1", Point(4.0, 5.0), time=2.0)
    b = RobotState("r2", Point(6.0, 5.0), time=2.0)
    da = _selector(rules).decide(MapView([call, WorldObject("r2", "robot", b.pose)], a))
    db = _selector(rules).decide(MapView([call, WorldObject("r1", "robot", a.pose)], b))
    assert (da.choice, db.choice) == (call.id, None)


def test_stale_calls_are_not_options(rules: RuleSet) -> None:
    call = _call("r9", (5.0, 5.0), t=0.0)
    d = _selector(rules).decide(MapView([call], RobotState("r1", Point(5, 5), time=10.0)))
    assert d.key == "GET-ITEM"


@pytest.mark.parametrize(("choose", "code", "col"), [
    ("{options: {type: comunication}, utility: {closer: position}}", "unknown-type", 45),
    # (options of a type placed at points: the location of a message is EveryWhere)
    ("{options: {type: item, where: \"kinds == 'x'\"}, utility: {closer: location}}",
     "cond-unknown-attribute", 59),
    ("{options: {type: communication}, utility: nearest}", "choose-utility", 70),
    ("{options: {type: item}, utility: {closer: location}, thresold: 1}",
     "unknown-key", 81),
])
def test_choose_is_checked(tmp_path: Path, choose: str, code: str, col: int) -> None:
    from mapfocus.diagnostics import Diagnostics
    from mapfocus.lang.rules import check_rules

    text = ("version: 1\nkind: rules\nimports: [b.yaml]\nselector:\n  initial: s\n  states:\n"
            f"    s:\n      rules:\n        - {{run: X, choose: {choose}}}\n      final: true\n")
    (tmp_path / "b.yaml").write_text("version: 1\nkind: behaviours\nllb:\n  X: {action: stop}\n")
    (tmp_path / "r.yaml").write_text(text)
    sink = Diagnostics()
    check_rules(tmp_path / "r.yaml", sink)
    assert [(d.code, d.mark.line, d.mark.col) for d in sink.items] == [(code, 9, col)]
