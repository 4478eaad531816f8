"""Message kinds, fields and intentions are declared once, in rules/messages.yaml:
the package's copy is that file, the protocol and the simulator read their
names from it, and the rule language checks the declaration like any other."""

from __future__ import annotations

from pathlib import Path

import pytest

from mapfocus.diagnostics import Diagnostics
from mapfocus.errors import ConfigError
from mapfocus.lang.rules import check_rules, load_rules
from mapfocus.model.messages import END_OF_INTENTION, HANDSHAKE_STEPS, Intention, Message
from mapfocus.robot import protocol
from mapfocus.robot.protocol import HANDSHAKE, Handshake, ProtocolError, load_handshake
from mapfocus.sim import sensors, support

ROOT = Path(__file__).resolve().parents[1]
DECLARED = ROOT / "rules" / "messages.yaml"
PACKAGED = ROOT / "mapfocus" / "data" / "messages.yaml"


def test_the_packaged_declaration_is_rules_messages_yaml() -> None:
    """`cp rules/messages.yaml mapfocus/data/messages.yaml` after editing it."""
    assert PACKAGED.read_bytes() == DECLARED.read_bytes()


def test_the_protocol_reads_the_declaration() -> None:
    assert load_handshake(DECLARED) == HANDSHAKE
    assert set(HANDSHAKE.kinds) == set(HANDSHAKE_STEPS)
    declared = load_rules(DECLARED).types.message_types
    assert {k: m.handshake for k, m in declared.items()} == {
        kind: step for step, kind in HANDSHAKE.kinds.items()}
    constants = [protocol.CALL, protocol.ACCEPT, protocol.REFUSE, protocol.CONFIRM,
                 protocol.DISMISS, protocol.RELEASE, protocol.HEARTBEAT]
    assert constants == [HANDSHAKE.kind(step) for step in HANDSHAKE_STEPS]


def test_the_simulator_takes_its_names_from_the_declaration() -> None:
    """What the radio and the two-robot rule use: what the simulation used before
    the names moved into the declaration (traces stay bit-identical)."""
    pact = (support.CONFIRM, support.HEARTBEAT, support.RELEASE)
    assert pact == ("confirm", "heartbeat", "release")
    intentions = dict(sensors.INTENTIONS)
    assert intentions == {"help_call": Intention("carry", "concerns"),
                          "answer_yes": Intention("support"), "confirm": Intention("lead")}
    assert set(sensors.ENDS) == {"answer_no", "dismiss", "release"}


def test_every_field_is_an_attribute_of_the_communication_it_becomes() -> None:
    """A typed World Modeler refuses an attribute its type does not declare."""
    types = HANDSHAKE.types
    attributes = types.object_types["communication"].attributes
    for mtype in types.message_types.values():
        for name, spec in mtype.fields.items():
            assert name in attributes, f"{mtype.name}.{name}"
            assert attributes[name].kind == spec.kind, f"{mtype.name}.{name}"


def test_an_intention_is_read_off_the_message() -> None:
    call = Message(HANDSHAKE.kind("call"), "r1", None, {"call": "r1/1", "concerns": "i-4"})
    yes = Message(HANDSHAKE.kind("accept"), "r2", "r1", {"call": "r1/1", "utility": 1.0})
    assert HANDSHAKE.intentions[call.kind].concerned(call) == "i-4"
    assert HANDSHAKE.intentions[yes.kind].concerned(yes) == "r1"
    assert END_OF_INTENTION.ends and not HANDSHAKE.intentions[yes.kind].ends


def _edited(tmp_path: Path, old: str, new: str) -> Path:
    text = DECLARED.read_text()
    assert old in text
    path = tmp_path / "messages.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


def test_a_renamed_message_renames_the_step(tmp_path: Path) -> None:
    path = _edited(tmp_path, "  help_call:\n", "  sos:\n")
    edited = load_handshake(path)
    assert edited.kind("call") == "sos" and "help_call" not in edited.messages
    assert edited.intentions["sos"] == Intention("carry", "concerns")


@pytest.mark.parametrize(("old", "new", "message"), [
    ("    handshake: heartbeat\n", "", "no message is the handshake's 'heartbeat'"),
    ("    handshake: dismiss\n", "    handshake: release\n",
     "'release' is the handshake step of dismiss, release"),
])
def test_every_step_needs_exactly_one_message(tmp_path: Path, old: str, new: str,
                                              message: str) -> None:
    with pytest.raises(ProtocolError, match=message):
        load_handshake(_edited(tmp_path, old, new))


@pytest.mark.parametrize(("old", "new", "code", "key_path"), [
    ("handshake: call\n", "handshake: cal\n", "enum", "messages.help_call.handshake"),
    ("{kind: carry, concerns: concerns}", "{kind: carry, concerns: item}", "unknown-field",
     "messages.help_call.intention.concerns"),
    ("intention: end\n", "intention: over\n", "enum", "messages.answer_no.intention"),
])
def test_the_rule_language_checks_the_declaration(tmp_path: Path, old: str, new: str,
                                                  code: str, key_path: str) -> None:
    sink = Diagnostics()
    assert check_rules(_edited(tmp_path, old, new), sink) is None
    assert [(d.code, d.key_path) for d in sink.items] == [(code, key_path)]
    with pytest.raises(ConfigError):
        load_handshake(tmp_path / "messages.yaml")


def test_a_handshake_is_built_from_any_registry() -> None:
    types = load_rules(DECLARED).types
    assert Handshake.from_types(types).kinds == HANDSHAKE.kinds
