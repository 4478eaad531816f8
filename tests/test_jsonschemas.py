"""Every shipped YAML file validates against the JSON Schema of its kind, and
the schemas reject what validation rejects for shape."""

from __future__ import annotations

from pathlib import Path

import jsonschema
import pytest
import yaml

from mapfocus.cli import main
from mapfocus.lang.jsonschemas import SCHEMAS

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted([*ROOT.glob("rules/*.yaml"), *ROOT.glob("behaviours/*.yaml"),
                  *ROOT.glob("scenarios/**/*.yaml"), *ROOT.glob("mapfocus/data/*.yaml"),
                  *ROOT.glob("tests/data/scenarios/valid-*.yaml")])


@pytest.mark.parametrize("kind", sorted(SCHEMAS))
def test_schemas_are_valid_draft_2020_12(kind: str) -> None:
    jsonschema.Draft202012Validator.check_schema(SCHEMAS[kind])


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT)))
def test_shipped_files_match_their_schema(path: Path) -> None:
    doc = yaml.safe_load(path.read_text())
    jsonschema.validate(doc, SCHEMAS[doc["kind"]])


@pytest.mark.parametrize("doc", [
    {"version": 1, "kind": "rules", "focsu": {}},
    {"version": 1, "kind": "behaviours", "hlb": {"X": {"tree": {"sequence": {"children": ["A"]}}}}},
    {"version": 1, "kind": "behaviours", "llb": {"X": {"with": {}}}},
    {"version": 1, "kind": "rules", "selector": {"initial": "a", "states": {"a": {}}}},
    {"version": 1, "kind": "scenario", "name": "x", "rules": "r.yaml"},
    {"version": 1, "kind": "scenario", "name": "x", "rules": "r.yaml", "robot_types": {},
     "dt": 0.5},
    {"version": 1, "kind": "scenario", "name": "x", "rules": "r.yaml",
     "robot_types": {"bot": {"sensors": {"camra": {}}}}},
    {"version": 1, "kind": "scenario", "name": "x", "rules": "r.yaml", "robot_types": {},
     "team": {"size": 2, "members": [{"id": "a", "type": "bot"}]}},
    {"version": 1, "kind": "scenario", "name": "x", "rules": "r.yaml", "robot_types": {},
     "radio": {"range": 0}},
    # protocols and a CB's protocol use (mapfocus.lang.protocolspec, CB_PROTOCOL)
    {"version": 1, "kind": "behaviours", "protocols": {"p": {"conversation": "c"}}},
    {"version": 1, "kind": "behaviours", "protocols": {"p": {"conversation": "c", "roles": {
        "r": {"initial": "s", "states": {"s": {"transitions": [{"input": "go",
                                                                "do": ["opne"]}]}}}}}}},
    {"version": 1, "kind": "behaviours", "protocols": {"p": {"conversation": "c", "roles": {
        "r": {"initial": "s", "states": {"s": 3}}}}}},
    {"version": 1, "kind": "behaviours", "protocols": {"p": {
        "conversation": "c", "params": {"t": -1},
        "roles": {"r": {"initial": "s", "states": {"s": None}}}}}},
    {"version": 1, "kind": "behaviours", "cb": {"C": {
        "roles": {"a": {"runs": "X"}, "b": {"runs": "X"}}, "recruit": {"by": "a"}}}},
    {"version": 1, "kind": "behaviours", "cb": {"C": {
        "roles": {"a": {"runs": "X"}, "b": {"runs": "X"}},
        "protocol": {"use": "p", "roles": {"a": "x", "b": "y"}}, "abort": {"mate_lost": 5}}}},
])
def test_schemas_reject_wrong_shapes(doc: dict[str, object]) -> None:
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, SCHEMAS[str(doc["kind"])])


def test_a_state_with_nothing_to_do_matches_the_schema_as_the_parser_reads_it() -> None:
    """``done:`` (null) is a protocol state without transitions for the loader
    (protocolspec._state); the JSON Schema says so too."""
    doc = yaml.safe_load("""
version: 1
kind: behaviours
protocols:
  p:
    conversation: c
    roles:
      r: {initial: s, states: {s: {transitions: [{input: go, goto: done}]}, done: }}
""")
    jsonschema.validate(doc, SCHEMAS["behaviours"])


def test_schema_command_prints_each_kind(capsys: pytest.CaptureFixture[str]) -> None:
    import json

    for kind in SCHEMAS:
        assert main(["schema", kind]) == 0
        assert json.loads(capsys.readouterr().out)["properties"]["kind"] == {"const": kind}


@pytest.mark.parametrize("kind", sorted(SCHEMAS))
def test_committed_schema_files_are_current(kind: str) -> None:
    """`schemas/KIND.json` (what the yaml-language-server comments point at) is
    `mapfocus schema KIND > schemas/KIND.json`."""
    import json

    assert json.loads((ROOT / "schemas" / f"{kind}.json").read_text()) == SCHEMAS[kind]
