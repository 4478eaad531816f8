"""One source per grammar: the keys the hand-written parsers of behaviour files
and of the Selector accept are the keys of the declarations that
mapfocus.lang.jsonschemas renders, so a key added to a declaration is known
to both, and a key it lacks to neither; and the schema objects' own checks
agree with the JSON Schema they render."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from mapfocus.diagnostics import Diagnostics
from mapfocus.lang import behaviourfiles as bf
from mapfocus.lang import protocolspec as ps
from mapfocus.lang import rules as rules_module
from mapfocus.lang import selector as sel
from mapfocus.lang.focusspec import FOCUS
from mapfocus.lang.jsonschemas import SCHEMAS, file_schema
from mapfocus.lang.kinds import FILE_KINDS
from mapfocus.lang.rules import check_rules
from mapfocus.lang.schema import INVALID, Field, Float, Int, Map, MapOf, Schema, Str
from mapfocus.lang.schema import Any as AnyValue
from mapfocus.lang.yamlsource import load_yaml_text

ROOT = Path(__file__).resolve().parents[1]
ADDED = "zz_added"

BEHAVIOURS = "version: 1\nkind: behaviours\n"
CB = f"""imports: [{ROOT / "behaviours" / "recruit.yaml"}]
llb:
  Stop: {{action: stop}}
cb:
  PAIR:
    roles:
      leader: {{runs: Stop%(role)s}}
      supporter: {{runs: Stop}}
    protocol: {{use: recruit, roles: {{leader: caller, supporter: volunteer}}%(protocol)s}}
    abort: {{timeout: 5%(abort)s}}%(cb)s
"""
#: A protocol with one hole per declaration of its grammar.
PROTOCOL = """version: 1
kind: behaviours
messages:
  ask: {fields: {c: id, v: float}}
  bid: {fields: {c: id, v: float}}
protocols:
  P:
    conversation: c%(protocol)s
    roles:
      a:
        initial: s%(role)s
        offers: {message: ask, keep: 1%(offers)s}
        states:
          s:
            transitions:
              - input: go
                do: [open, {send: {message: ask, to: broadcast, fields: {v: 1}%(send)s}}]
                goto: t%(transition)s
              - {input: take, do: [join, {send: {message: bid, fields: {v: 2}}}], goto: t}
          t:
            bids: {accept: bid, value: v%(bids)s}%(state)s
            transitions:
              - {after: 1, do: [{award: {winner: ask, fields: {v: 3}%(award)s}}], goto: s}
              - {after: 2, goto: s}
"""
SELECTOR = f"""version: 1
kind: rules
imports: [{ROOT / "behaviours" / "foraging.yaml"}]
selector:
  initial: a
  states:
    a:
      rules:
        - run: GET-ITEM%(rule)s%(choose)s
      transitions:
        - {{when: "true", to: a%(transition)s}}%(state)s%(selector)s
"""
CHOOSE = ("\n          choose:\n            options: {type: item%(options)s}\n"
          "            utility: {closer: location}%(choice)s")


@dataclass(frozen=True)
class Case:
    """Where the parser reads ``declaration``, and a file with ``ADDED`` there."""

    name: str
    declaration: Map
    text: str
    path: str  # the key path of the added key

    @property
    def kind(self) -> str:
        return "behaviours" if self.text.startswith(BEHAVIOURS) else "rules"


def _cb(at: str) -> str:
    holes = dict.fromkeys(("role", "protocol", "abort", "cb"), "")
    holes[at] = f"\n    {ADDED}: 1" if at == "cb" else f", {ADDED}: 1"
    return BEHAVIOURS + CB % holes


def _protocol(at: str) -> str:
    holes = dict.fromkeys(("protocol", "role", "offers", "state", "transition", "send",
                           "bids", "award"), "")
    if at == "protocol":
        holes[at] = f"\n    {ADDED}: 1"
    elif at == "role":
        holes[at] = f"\n        {ADDED}: 1"
    elif at == "state":
        holes[at] = f"\n            {ADDED}: 1"
    elif at == "transition":
        holes[at] = f"\n                {ADDED}: 1"
    else:
        holes[at] = f", {ADDED}: 1"
    return PROTOCOL % holes


def _selector(at: str) -> str:
    holes = dict.fromkeys(("rule", "choose", "options", "choice", "transition", "state",
                           "selector"), "")
    if at in ("options", "choice"):
        inner = dict.fromkeys(("options", "choice"), "")
        inner[at] = f", {ADDED}: 1" if at == "options" else f"\n            {ADDED}: 1"
        holes["choose"] = CHOOSE % inner
    elif at == "rule":
        holes["rule"] = f"\n          {ADDED}: 1"
    elif at == "transition":
        holes["transition"] = f", {ADDED}: 1"
    else:
        holes[at] = f"\n      {ADDED}: 1" if at == "state" else f"\n  {ADDED}: 1"
    return SELECTOR % holes


def _tree(tree: str) -> str:
    return BEHAVIOURS + f"hlb:\n  Idle:\n    tree: {tree}\n"


CASES = [
    Case("llb", bf.DEFINITIONS["llb"], BEHAVIOURS + f"llb:\n  Stop: {{action: stop, {ADDED}: 1}}\n",
         f"llb.Stop.{ADDED}"),
    Case("hlb", bf.DEFINITIONS["hlb"],
         BEHAVIOURS + f"hlb:\n  Idle: {{tree: {{action: stop}}, {ADDED}: 1}}\n",
         f"hlb.Idle.{ADDED}"),
    Case("parameter", bf.PARAM_DECL,
         BEHAVIOURS + f"hlb:\n  Idle:\n    params: {{s: {{kind: float, {ADDED}: 1}}}}\n"
         "    tree: {action: stop}\n", f"hlb.Idle.params.s.{ADDED}"),
    Case("cb", bf.DEFINITIONS["cb"], _cb("cb"), f"cb.PAIR.{ADDED}"),
    Case("role", bf.ROLE, _cb("role"), f"cb.PAIR.roles.leader.{ADDED}"),
    Case("protocol use", bf.CB_PROTOCOL, _cb("protocol"), f"cb.PAIR.protocol.{ADDED}"),
    Case("protocol", ps.PROTOCOL, _protocol("protocol"), f"protocols.P.{ADDED}"),
    Case("protocol role", ps.ROLE, _protocol("role"), f"protocols.P.roles.a.{ADDED}"),
    Case("offers", ps.OFFERS, _protocol("offers"), f"protocols.P.roles.a.offers.{ADDED}"),
    Case("protocol state", ps.STATE, _protocol("state"),
         f"protocols.P.roles.a.states.t.{ADDED}"),
    Case("protocol transition", ps.TRANSITION, _protocol("transition"),
         f"protocols.P.roles.a.states.s.transitions[0].{ADDED}"),
    Case("send", ps.SEND, _protocol("send"),
         f"protocols.P.roles.a.states.s.transitions[0].do[1].send.{ADDED}"),
    Case("bids", ps.BIDS, _protocol("bids"), f"protocols.P.roles.a.states.t.bids.{ADDED}"),
    Case("award", ps.AWARD, _protocol("award"),
         f"protocols.P.roles.a.states.t.transitions[0].do[0].award.{ADDED}"),
    Case("abort", bf.ABORT, _cb("abort"), f"cb.PAIR.abort.{ADDED}"),
    Case("inline action", bf.INLINE_ACTION, _tree(f"{{action: stop, {ADDED}: 1}}"),
         f"hlb.Idle.tree.{ADDED}"),
    Case("sequence", bf.COMPOSITE_BODIES["sequence"],
         _tree(f"{{sequence: {{memory: true, children: [{{action: stop}}], {ADDED}: 1}}}}"),
         f"hlb.Idle.tree.sequence.{ADDED}"),
    Case("parallel", bf.COMPOSITE_BODIES["parallel"],
         _tree(f"{{parallel: {{children: [{{action: stop}}], {ADDED}: 1}}}}"),
         f"hlb.Idle.tree.parallel.{ADDED}"),
    Case("retry", bf.DECORATOR_BODIES["retry"],
         _tree(f"{{retry: {{attempts: 2, child: {{action: stop}}, {ADDED}: 1}}}}"),
         f"hlb.Idle.tree.retry.{ADDED}"),
    Case("selector", sel.SELECTOR, _selector("selector"), f"selector.{ADDED}"),
    Case("state", sel.STATE, _selector("state"), f"selector.states.a.{ADDED}"),
    Case("rule", sel.RULE, _selector("rule"), f"selector.states.a.rules[0].{ADDED}"),
    Case("transition", sel.TRANSITION, _selector("transition"),
         f"selector.states.a.transitions[0].{ADDED}"),
    Case("choose", sel.CHOICE, _selector("choice"), f"selector.states.a.rules[0].choose.{ADDED}"),
    Case("options", sel.OPTIONS, _selector("options"),
         f"selector.states.a.rules[0].choose.options.{ADDED}"),
    Case("focus", FOCUS, f"version: 1\nkind: rules\nfocus:\n  metrics: {{item: everywhere}}\n"
         f"  {ADDED}: 1\n", f"focus.{ADDED}"),
]


def _parse(case: Case, tmp_path: Path) -> list[str]:
    """The codes the loader reports at the added key."""
    path = tmp_path / "case.yaml"
    path.write_text(case.text)
    sink = Diagnostics()
    check_rules(path, sink)
    return [d.code for d in sink.items if d.key_path == case.path]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_an_undeclared_key_is_refused_by_the_parser_and_the_schema(
        case: Case, tmp_path: Path) -> None:
    assert _parse(case, tmp_path) == ["unknown-key"]
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(yaml.safe_load(case.text), file_schema(case.kind))  # type: ignore[arg-type]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_a_key_added_to_a_declaration_is_accepted_by_both(
        case: Case, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(case.declaration.fields, ADDED, Field(AnyValue))  # type: ignore[arg-type]
    assert _parse(case, tmp_path) == []
    jsonschema.validate(yaml.safe_load(case.text), file_schema(case.kind))  # type: ignore[arg-type]


def test_every_section_the_loader_reads_has_a_schema(monkeypatch: pytest.MonkeyPatch) -> None:
    for kind in ("rules", "behaviours"):
        assert list(SCHEMAS[kind]["properties"]) == list(rules_module.TOP_KEYS[kind])
    monkeypatch.setitem(rules_module.TOP_KEYS, "rules", (*rules_module.TOP_KEYS["rules"], "x"))
    with pytest.raises(KeyError, match="'x' section of rules files"):
        file_schema("rules")


def test_schemas_cover_every_file_kind() -> None:
    assert tuple(SCHEMAS) == FILE_KINDS


# -- the schema objects' own checks agree with the JSON Schema they render --------------
AGREEING: list[Schema[Any]] = [
    Float(gt=0), Float(min=-1, max=2.5), Int(min=1), Str(enum=["a", "b"]),
    MapOf(Int(), min_len=2), bf.ABORT, sel.TRANSITION, bf.PARAM_DECL,
]
PLAIN = st.recursive(
    st.none() | st.booleans() | st.integers(-3, 3) | st.sampled_from(["a", "b", "to", "when"])
    # Quarters: floats that JSON writes as YAML floats too (never 1e-05, a YAML string).
    | st.integers(-12, 12).filter(lambda i: i % 4).map(lambda i: i / 4),
    lambda inner: st.lists(inner, max_size=3)
    | st.dictionaries(st.sampled_from(["mate_lost", "timeout", "when", "to", "kind", "x"]),
                      inner, max_size=3),
    max_leaves=6)


@given(value=PLAIN, index=st.integers(0, len(AGREEING) - 1))
def test_a_schema_accepts_what_its_json_schema_accepts(value: Any, index: int) -> None:
    schema = AGREEING[index]
    sink = Diagnostics()
    checked = schema.check(load_yaml_text(json.dumps(value)), sink, "v")
    ours = checked is not INVALID and not sink.has_errors
    theirs = jsonschema.Draft202012Validator(schema.to_json_schema()).is_valid(value)
    assert ours == theirs, (value, [d.format() for d in sink.items])


def test_an_open_bound_is_open_in_both() -> None:
    positive = Float(gt=0)
    assert positive.to_json_schema() == {"type": "number", "exclusiveMinimum": 0}
    sink = Diagnostics()
    assert positive.check(load_yaml_text("0"), sink, "s") is INVALID
    assert positive.check(load_yaml_text("0.001"), sink, "s") == 0.001
    assert [d.code for d in sink.items] == ["range"]
