"""Message kinds, fields and intentions are declared once, in rules/messages.yaml:
the package's copy is that file, the protocol (behaviours/recruit.yaml), the radio
and the carry rule take their names from it, and the rule language checks the
declaration like any other."""

from __future__ import annotations

from pathlib import Path

import pytest

from mapfocus.diagnostics import Diagnostics
from mapfocus.lang.rules import check_rules, load_rules, package_messages
from mapfocus.lang.scenario import load_scenario
from mapfocus.model.messages import END_OF_INTENTION, Intention, Message
from mapfocus.sim import sensors

ROOT = Path(__file__).resolve().parents[1]
DECLARED = ROOT / "rules" / "messages.yaml"
PACKAGED = ROOT / "mapfocus" / "data" / "messages.yaml"


def test_the_packaged_declaration_is_rules_messages_yaml() -> None:
    """`cp rules/messages.yaml mapfocus/data/messages.yaml` after editing it."""
    assert PACKAGED.read_bytes() == DECLARED.read_bytes()
    assert package_messages().message_types == load_rules(DECLARED).types.message_types


def test_the_carry_rule_takes_its_messages_from_the_declaration() -> None:
    """The shipped scenario names no message: the kinds come from `support:`."""
    declared = load_rules(DECLARED).types.message_types
    assert {k: m.support for k, m in declared.items() if m.support} == {
        "confirm": "opens", "heartbeat": "declares", "release": "ends"}
    task = load_scenario(ROOT / "scenarios" / "foraging.yaml").task
    assert (task.opened_by, task.declared_by, task.ended_by) == (
        "confirm", "heartbeat", ("release",))


def test_the_radio_takes_intentions_from_the_declaration() -> None:
    """What the radio uses: what the simulation used before the names moved
    into the declaration (traces stay bit-identical)."""
    intentions = dict(sensors.INTENTIONS)
    assert intentions == {"help_call": Intention("carry", "concerns"),
                          "answer_yes": Intention("support"), "confirm": Intention("lead")}
    assert set(sensors.ENDS) == {"answer_no", "dismiss", "release"}


def test_every_field_is_an_attribute_of_the_communication_it_becomes() -> None:
    """A typed World Modeler refuses an attribute its type does not declare."""
    types = package_messages()
    attributes = types.object_types["communication"].attributes
    for mtype in types.message_types.values():
        for name, spec in mtype.fields.items():
            assert name in attributes, f"{mtype.name}.{name}"
            assert attributes[name].kind == spec.kind, f"{mtype.name}.{name}"


def test_an_intention_is_read_off_the_message() -> None:
    call = Message("help_call", "r1", None, {"call": "r1/1", "concerns": "i-4"})
    yes = Message("answer_yes", "r2", "r1", {"call": "r1/1", "utility": 1.0})
    assert sensors.INTENTIONS[call.kind].concerned(call) == "i-4"
    assert sensors.INTENTIONS[yes.kind].concerned(yes) == "r1"
    assert END_OF_INTENTION.ends and not sensors.INTENTIONS[yes.kind].ends


def _edited(tmp_path: Path, old: str, new: str) -> Path:
    text = DECLARED.read_text()
    assert old in text
    path = tmp_path / "messages.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(("old", "new", "code", "key_path"), [
    ("support: opens ", "support: open ", "enum", "messages.confirm.support"),
    ("{kind: carry, concerns: concerns}", "{kind: carry, concerns: item}", "unknown-field",
     "messages.help_call.intention.concerns"),
    ("intention: end\n", "intention: over\n", "enum", "messages.answer_no.intention"),
    ("    doc: I am still with you\n", "    handshake: heartbeat\n", "unknown-key",
     "messages.heartbeat.handshake"),
])
def test_the_rule_language_checks_the_declaration(tmp_path: Path, old: str, new: str,
                                                  code: str, key_path: str) -> None:
    sink = Diagnostics()
    assert check_rules(_edited(tmp_path, old, new), sink) is None
    assert [(d.code, d.key_path) for d in sink.items] == [(code, key_path)]
