"""The loader reads numbers as the YAML 1.2 core schema does (issue 13).

PyYAML resolves scalars by YAML 1.1, where ``1e3`` is a string (a float needs
a dot) and ``1_000``, ``0b101``, ``017`` (octal) and ``1:30`` (sexagesimal)
are numbers. mapfocus follows YAML 1.2's core schema instead; ``017`` is read
as a string on purpose (it is 15 to YAML 1.1 and 17 to 1.2, so either
reading would surprise someone).

The differential reference is PyYAML itself, fed implicit resolvers built
here from the 1.2.2 spec's table (section 10.3.2), apart from the loader's
own code: any scalar on which the two disagree is a bug in one of them.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from mapfocus.diagnostics import Diagnostics
from mapfocus.lang.scenario import check_scenario
from mapfocus.lang.yamlsource import core_number, load_yaml, load_yaml_text, to_python

ROOT = Path(__file__).parent.parent


class Core12Loader(yaml.SafeLoader):
    """PyYAML with the YAML 1.2 core schema's int and float resolvers (less
    leading-zero decimals, which mapfocus keeps as strings on purpose)."""


Core12Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers
            if tag not in ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float")]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_SPEC_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_SPEC_FLOAT = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                         r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")
_LEADING_ZERO = re.compile(r"^[-+]?0[0-9]+$")


def _spec_scalar(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> Any:
    text = str(node.value)
    if _LEADING_ZERO.match(text):
        return text
    if _SPEC_INT.match(text):
        base = {"0o": 8, "0x": 16}.get(text[:2], 10)
        return int(text[2:] if base != 10 else text, base)
    if _SPEC_FLOAT.match(text):
        lowered = text.lower()
        if lowered.endswith(".inf"):
            return -math.inf if text.startswith("-") else math.inf
        return math.nan if lowered == ".nan" else float(text)
    return text


Core12Loader.add_implicit_resolver(  # type: ignore[no-untyped-call]
    "!spec-number", re.compile(r"^[-+.0-9]"), list("-+.0123456789"))
Core12Loader.add_constructor("!spec-number", _spec_scalar)


def reference(text: str) -> Any:
    return yaml.load(text, Loader=Core12Loader)  # a SafeLoader subclass: safe


def ours(text: str) -> Any:
    return to_python(load_yaml_text(text))


def same(a: Any, b: Any) -> bool:
    """Equal, with NaN equal to NaN and int and float told apart."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


FLOATS = {"1e3": 1000.0, "2.5E1": 25.0, "-1.5e-3": -0.0015, ".inf": math.inf,
          "-.inf": -math.inf, "+.INF": math.inf, "1.": 1.0, ".5": 0.5, "6.02e+23": 6.02e23}
INTS = {"0x10": 16, "0o17": 15, "7": 7, "-3": -3, "+4": 4, "0": 0}
STRINGS = ["1_000", "0b101", "017", "1:30", "190:20:30", "0x", "1e", "e3", "._", "-0x10",
           "1.2.3", "0o8", "1e3e3", "inf", "nan", "--1"]


@pytest.mark.parametrize(("text", "value"), [*FLOATS.items(), *INTS.items()])
def test_core_numbers(text: str, value: float) -> None:
    got = ours(f"v: {text}")["v"]
    assert same(got, value), (text, got)
    assert same(reference(f"v: {text}")["v"], value)


def test_nan_is_a_float() -> None:
    for text in (".nan", ".NaN", ".NAN"):
        got = ours(f"v: {text}")["v"]
        assert isinstance(got, float) and math.isnan(got)


@pytest.mark.parametrize("text", STRINGS)
def test_yaml_1_1_numbers_are_strings(text: str) -> None:
    assert ours(f"v: {text}")["v"] == text
    assert reference(f"v: {text}")["v"] == text


def test_quoted_numbers_stay_strings() -> None:
    assert ours("a: '1e3'\nb: \"0x10\"\nc: !!str 7") == {"a": "1e3", "b": "0x10", "c": "7"}


def test_explicit_tags_take_the_same_forms() -> None:
    assert ours("a: !!float 1e3\nb: !!int 0x10\nc: !!float 2") == {"a": 1000.0, "b": 16,
                                                                    "c": 2.0}
    for bad in ("!!int 1_000", "!!int 1e3", "!!float 1:30", "!!int 017"):
        sink = Diagnostics()
        assert load_yaml("t.yaml", text=f"v: {bad}", diagnostics=sink) is None
        assert [d.code for d in sink.items] == ["yaml-tag-value"], bad


def test_yes_and_no_are_still_ambiguous_booleans() -> None:
    sink = Diagnostics()
    assert load_yaml("t.yaml", text="a: yes\nb: no\nc: on\n", diagnostics=sink) is None
    assert [d.code for d in sink.items] == ["yaml-ambiguous-bool"] * 3


def test_a_yaml_1_1_number_where_a_number_is_expected_is_a_located_error(
        tmp_path: Path) -> None:
    text = (ROOT / "scenarios" / "foraging.yaml").read_text(encoding="utf-8")
    rules = str(ROOT / "rules" / "foraging.yaml")
    text = text.replace("../rules/foraging.yaml", rules).replace("seed: 1", "seed: 1_000")
    text = text.replace("time_limit: 1200", "time_limit: 1.2e3")
    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    sink = Diagnostics()
    scenario = check_scenario(path, sink)
    assert scenario is None
    errors = [d for d in sink.items if d.severity == "error"]
    assert [(d.code, d.mark.line, d.key_path) for d in errors] == [("type", 9, "seed")]
    assert "1_000" in errors[0].message


def test_a_float_in_exponent_form_is_accepted_where_a_number_is_expected(
        tmp_path: Path) -> None:
    text = (ROOT / "scenarios" / "foraging.yaml").read_text(encoding="utf-8")
    text = text.replace("../rules/foraging.yaml", str(ROOT / "rules" / "foraging.yaml"))
    text = text.replace("time_limit: 1200", "time_limit: 1.2e3").replace("dt: 0.05", "dt: 5e-2")
    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    scenario = check_scenario(path, Diagnostics())
    assert scenario is not None
    assert (scenario.time_limit, scenario.dt) == (1200.0, 0.05)


NUMBERISH = st.text(alphabet="0123456789+-._eExXoObB:inINfFaA", min_size=1, max_size=8)


@given(NUMBERISH)
@settings(max_examples=300, derandomize=True)
def test_differential_against_the_spec_table(text: str) -> None:
    """Every plain scalar made of number characters reads as the reference reads it."""
    doc = f"v: {text}"
    try:
        expected = reference(doc)
    except yaml.YAMLError:
        return  # not a plain scalar at all (e.g. starts with an indicator)
    if isinstance(expected["v"], bool):
        return  # NO, on: YAML 1.1 booleans, refused on purpose (yaml-ambiguous-bool)
    got = ours(doc)
    assert same(got["v"], expected["v"]), (text, got["v"], expected["v"])


@given(st.text(alphabet="0123456789+-._eE", min_size=1, max_size=10))
@settings(max_examples=200, derandomize=True)
def test_core_number_agrees_with_python_where_both_read_a_number(text: str) -> None:
    value = core_number(text)
    if isinstance(value, float) and not math.isnan(value) and "_" not in text:
        assert value == float(text)
