"""Messages with fields (issue 11, point 1): ``send`` takes ``to:`` and
``fields:`` as expressions of the condition language, checked against the
``messages:`` declaration, evaluated on the sender's focused map; a message
declared with ``becomes:`` puts what it reports into the receiver's world
model (the World Modeler does it, so every world alike)."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import rule_corpus

from mapfocus.errors import ConfigError
from mapfocus.lang.rules import load_rules, load_rules_text
from mapfocus.model.messages import Becomes, Message, as_world_object
from mapfocus.model.modeler import Upsert, WorldModeler
from mapfocus.model.perception import CameraSpec
from mapfocus.model.space import Point
from mapfocus.robot.team import Team
from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

MESSAGES = """
messages:
  item_report:
    doc: I saw this item there
    fields: {item: id, position: point, seen: int}
    becomes: {type: item, id: item, at: position}
"""

BEHAVIOURS = """version: 1
kind: behaviours
""" + MESSAGES + """
llb:
  REPORT:
    doc: tell r2 of the item nearest to me, where it is and how many items I see
    action: send
    with:
      message: item_report
      to: '"r2"'
      fields:
        item: nearest item
        position: point(me.x + min_distance item, me.y)
        seen: count item
"""

RULES = """version: 1
kind: rules
imports: [behaviours.yaml]
focus: {metrics: {item: {radius: 50}, communication: everywhere}}
selector:
  initial: s
  states:
    s:
      rules:
        - {when: 'me.id == "r1" and any item', run: REPORT}
"""


def _files(tmp_path: Path, behaviours: str = BEHAVIOURS) -> Path:
    (tmp_path / "behaviours.yaml").write_text(behaviours)
    rules = tmp_path / "rules.yaml"
    rules.write_text(RULES)
    return rules


def _errors(text: str) -> list[str]:
    with pytest.raises(ConfigError) as err:
        load_rules_text(text)
    return [f"{d.code} {d.message}" for d in err.value.diagnostics]


def test_a_report_puts_the_item_the_sender_saw_into_the_receivers_map(tmp_path: Path) -> None:
    rules = load_rules(_files(tmp_path))
    blind = CameraSpec(range=0.5, fov=None)  # r2 cannot see the item itself
    world = ScriptedWorld(arena=(10, 10), items={"i-7": (3.0, 1.0)}, dt=0.1, seed=1,
                          robots=[RobotSpec("r1", (1.0, 1.0)),
                                  RobotSpec("r2", (8.0, 8.0), camera=blind)])
    team = Team.build(rules, world, seed=1)
    for _ in range(10):
        team.step()
    r2 = team.members["r2"]
    told = r2.modeler.view.snapshot().get("i-7")
    assert told is not None and told.type == "item"
    assert told.location == Point(3.0, 1.0)  # where r1's focused map had it
    assert told.source.startswith("msg:r1#")  # the message is its source
    assert "i-7" in {o.id for o in r2.focuser.focused_map.of_type("item")}
    # and the message is a communication object whose attributes are its fields,
    # evaluated on r1's focused map (one item in view: seen 1, an int)
    reports = [o for o in r2.modeler.view.snapshot().values()
               if o.type == "communication" and o.attributes.get("kind") == "item_report"]
    assert reports and reports[0].attributes["item"] == "i-7"
    assert reports[0].attributes["seen"] == 1 and isinstance(reports[0].attributes["seen"], int)
    assert reports[0].attributes["sender"] == "r1" and reports[0].attributes["addressee"] == "r2"


def test_to_an_expression_that_gives_no_id_sends_nothing(tmp_path: Path) -> None:
    behaviours = BEHAVIOURS.replace("""to: '"r2"'""", "to: me.partner")  # I have none
    rules = load_rules(_files(tmp_path, behaviours))
    world = ScriptedWorld(items={"i-7": (3.0, 1.0)}, dt=0.1, seed=1,
                          robots=[RobotSpec("r1", (1.0, 1.0)), RobotSpec("r2", (8.0, 8.0))])
    team = Team.build(rules, world, seed=1)
    for _ in range(10):
        team.step()
    assert world.robot("r2").receive() == []


def test_fields_are_checked_against_the_message_declaration() -> None:
    text = "version: 1\nkind: behaviours\n" + MESSAGES + """
llb:
  A:
    action: send
    with: {message: item_report, fields: {item: me.holding, positon: "point(1, 2)", seen: 1}}
  B:
    action: send
    with: {message: item_report, fields: {item: me.holding}}
  C:
    action: send
    with: {message: item_report, to: count item,
           fields: {item: 3, position: me.x, seen: '"many"'}}
"""
    assert _errors(text) == [
        "message-missing-field message 'item_report' needs field 'position' (point)",
        "message-unknown-field message 'item_report' has no field 'positon'",
        "message-missing-field message 'item_report' needs fields 'position' (point), "
        "'seen' (int)",
        "expr-type this expression is a number, but an id is wanted here",
        "message-field-type this expression is a number, but an id is wanted here",
        "message-field-type this expression is a number, but a point is wanted here",
        "message-field-type this expression is a string, but a number is wanted here",
    ]


def test_a_send_without_fields_sends_a_bare_message_as_before() -> None:
    rules = load_rules_text("version: 1\nkind: behaviours\n" + MESSAGES + """
llb:
  A: {action: send, with: {message: item_report, to: partner}}
""")
    assert "A" in rules.behaviours.defs


def test_becomes_is_checked_where_it_is_declared() -> None:
    errors = _errors("""version: 1
kind: rules
messages:
  a:
    fields: {item: float, at: point}
    becomes: {type: itme, id: item, at: where}
  b:
    fields: {item: id}
    becomes: {type: item, id: item}
""")
    assert errors == [
        "unknown-type unknown object type 'itme'",
        "becomes-kind field 'item' is float; the id of the object it becomes must be id or str",
        "unknown-field 'becomes' takes its at from 'where', which is not a field of the message",
        "becomes-placement objects of type 'item' are located at a point: give 'at', "
        "a point field",
    ]


def test_the_world_modeler_turns_a_message_into_what_it_becomes() -> None:
    rules = load_rules_text("version: 1\nkind: rules\n" + MESSAGES)
    wm = WorldModeler(types=rules.types)
    report = Message("item_report", "r1", "r2", {"item": "i-1", "position": (2.0, 5.0, 0.0),
                                                 "seen": 1}, sent_at=3.0, seq=4)
    wm.apply([Upsert(as_world_object(report))])
    item = wm.view.snapshot().get("i-1")
    assert item is not None and (item.location, item.source, item.timestamp) == (
        Point(2.0, 5.0), "msg:r1#4", 3.0)
    # a report of no valid point still lands as a message, and makes no item
    bad = Message("item_report", "r1", "r2", {"item": "i-2", "seen": 1}, seq=5)
    wm.apply([Upsert(as_world_object(bad))])
    assert wm.view.snapshot().get("i-2") is None
    assert wm.view.snapshot().get("msg:r1#5") is not None
    assert rules.types.message_types["item_report"].becomes == Becomes("item", "item",
                                                                       "position")


def test_message_fields_are_attributes_of_communication_objects() -> None:
    """What a declared message carries is declared on ``communication`` too, so
    the World Modeler accepts the message and conditions can read its fields."""
    rules = load_rules_text("version: 1\nkind: rules\n" + MESSAGES)
    attrs = rules.types.object_types["communication"].attributes
    assert (attrs["item"].kind, attrs["position"].kind, attrs["seen"].kind) == (
        "id", "point", "int")


# -- the corpus: one mistake per file, its located diagnostics golden ---------------------------
_CORPUS = rule_corpus("messages", "tests/test_message_fields.py")
CORPUS, CASES = _CORPUS.folder, _CORPUS.cases


_diagnostics, _golden = _CORPUS.diagnostics, _CORPUS.golden


@pytest.mark.parametrize("case", CASES)
def test_golden_each_wrong_file_gives_exactly_its_located_diagnostics(case: str) -> None:
    got = _diagnostics(case)
    assert got, f"{case} validates"
    assert got == _golden()[case]
    assert all(line.startswith(case) for line in got)


def test_the_corpus_covers_every_new_code() -> None:
    codes = {line.split("error[")[1].split("]")[0]
             for lines in _golden().values() for line in lines}
    assert {"message-unknown-field", "message-missing-field", "message-field-type",
            "expr-type", "becomes-kind", "becomes-placement", "unknown-type",
            "unknown-field"} <= codes


def test_the_guides_example_puts_the_scouts_item_into_its_mates_map() -> None:
    """docs/authoring.md, "Messages with fields": r1 stands beside an item r2
    cannot see, reports it, and r2's focused map then holds it where r1 is."""
    rules = load_rules(Path(__file__).resolve().parents[1] / "docs" / "examples"
                       / "report-rules.yaml")
    world = ScriptedWorld(arena=(10, 10), items={"i-1": (4.0, 2.0)}, dt=0.1, seed=2,
                          robots=[RobotSpec("r1", (4.0, 2.2)),
                                  RobotSpec("r2", (8.0, 8.0), camera=CameraSpec(range=0.5))])
    team = Team.build(rules, world, seed=2)
    for _ in range(5):
        team.step()
    mine = {o.id: o for o in team.members["r2"].focuser.focused_map.of_type("item")}
    assert "i-1" in mine and mine["i-1"].location == Point(4.0, 2.2)
