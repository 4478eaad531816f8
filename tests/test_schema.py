"""Tests of the declarative node validator."""

from __future__ import annotations

import json
import typing

import pytest

from mapfocus.diagnostics import Diagnostic, Diagnostics
from mapfocus.lang import schema as s
from mapfocus.lang.yamlsource import Node, load_yaml_text


def node(text: str) -> Node:
    return load_yaml_text(text, name="c.yaml")


def run(
    text: str, spec: s.Schema[typing.Any], key_path: str = ""
) -> tuple[object, list[Diagnostic]]:
    sink = Diagnostics()
    return s.validate(node(text), spec, sink, key_path), sink.items


def where(items: list[Diagnostic]) -> list[tuple[str, int, int, str | None]]:
    return [(d.code, d.mark.line, d.mark.col, d.key_path) for d in items]


ITEM = s.Map(
    {
        "radius": s.Field(s.Float(min=0), required=True, doc="reach in metres"),
        "ttl": s.Field(s.Int(min=1), default=5, doc="lifetime in ticks"),
        "mode": s.Field(s.Str(enum=["near", "far"])),
    },
    name="item",
    doc="one focus item",
)
FOCUS = s.Map(
    {
        "item": s.Field(ITEM, required=True),
        "items": s.Field(s.List(ITEM)),
        "weights": s.Field(s.MapOf(s.Float(), key=s.Str(pattern=r"[a-z_]+"))),
        "enabled": s.Field(s.Bool(), default=True),
    },
    name="focus",
)
CONFIG = s.Map({"focus": s.Field(FOCUS, required=True)}, name="config")


def test_valid_document_gives_plain_values_and_defaults() -> None:
    value, items = run("focus:\n  item: {radius: 2}\n  weights: {robot: 1, wall: 0.5}\n", CONFIG)
    assert items == []
    assert value == {
        "focus": {
            "item": {"radius": 2.0, "ttl": 5},
            "weights": {"robot": 1.0, "wall": 0.5},
            "enabled": True,
        }
    }


def test_defaults_are_copied_not_shared() -> None:
    spec = s.Map({"tags": s.Field(s.List(s.Str()), default=[])})
    first, _ = run("{}", spec)
    second, _ = run("{}", spec)
    assert isinstance(first, dict) and isinstance(second, dict)
    first["tags"].append("x")
    assert second["tags"] == []


def test_unknown_key_gets_did_you_mean() -> None:
    _, items = run("radius: 1\nradus: 2\n", ITEM, "focus.item")
    assert where(items) == [("unknown-key", 2, 1, "focus.item.radus")]
    assert items[0].message == "unknown key 'radus'"
    assert items[0].hint == "did you mean 'radius'?"


def test_unknown_key_without_close_match_lists_allowed_keys() -> None:
    _, items = run("radius: 1\nzzz: 2\n", ITEM)
    assert items[0].hint == "allowed keys: mode, radius, ttl"


def test_extra_keys_pass_through_when_allowed() -> None:
    spec = s.Map({"a": s.Field(s.Int())}, extra=True)
    assert run("a: 1\nb: [x]\n", spec) == ({"a": 1, "b": ["x"]}, [])


def test_missing_required_key_is_reported_at_the_mapping() -> None:
    value, items = run("focus:\n  item:\n    ttl: 3\n", CONFIG)
    assert where(items) == [("missing-key", 3, 5, "focus.item.radius")]
    assert items[0].message == "missing required key 'radius'"
    assert value == {"focus": {"item": {"ttl": 3}, "enabled": True}}


@pytest.mark.parametrize(
    ("spec", "text", "message"),
    [
        (s.Float(), "abc", "expected float, got str 'abc'"),
        (s.Float(), "true", "expected float, got bool true"),
        (s.Int(), "1.5", "expected int, got float 1.5"),
        (s.Int(), "false", "expected int, got bool false"),
        (s.Str(), "12", "expected str, got int 12"),
        (s.Bool(), "'true'", "expected bool, got str 'true'"),
        (s.Null, "0", "expected null, got int 0"),
        (s.List(s.Int()), "{a: 1}", "expected list of int, got mapping"),
        (s.MapOf(s.Int()), "[1]", "expected mapping of str to int, got list"),
        (ITEM, "3", "expected item, got int 3"),
        (s.Float(allow_int=False), "3", "expected float, got int 3"),
    ],
)
def test_wrong_types(spec: s.Schema[typing.Any], text: str, message: str) -> None:
    value, items = run(text, spec, "x")
    assert value is s.INVALID
    assert [(d.code, d.message, d.key_path) for d in items] == [("type", message, "x")]


def test_bool_is_never_a_number_but_int_is_a_float() -> None:
    assert run("3", s.Float()) == (3.0, [])
    assert run("true", s.Int())[0] is s.INVALID


def test_range_enum_pattern_and_length() -> None:
    spec = s.Map(
        {
            "n": s.Field(s.Int(min=0, max=9)),
            "f": s.Field(s.Float(max=1)),
            "mode": s.Field(s.Str(enum=["scan", "track"])),
            "id": s.Field(s.Str(pattern=r"[a-z]+")),
            "pose": s.Field(s.List(s.Float(), min_len=2, max_len=3)),
        }
    )
    _, items = run("n: 10\nf: 1.5\nmode: trak\nid: Ab\npose: [1, 2, 3, 4]\n", spec)
    assert where(items) == [
        ("range", 1, 4, "n"),
        ("range", 2, 4, "f"),
        ("enum", 3, 7, "mode"),
        ("pattern", 4, 5, "id"),
        ("length", 5, 7, "pose"),
    ]
    assert items[0].message == "expected a number between 0 and 9, got 10"
    assert items[2].hint == "did you mean 'track'?"


def test_nested_key_paths_with_list_indices() -> None:
    text = (
        "focus:\n  item: {radius: 1}\n  items:\n    - radius: 1\n    - radius: -2\n      ttl: x\n"
    )
    value, items = run(text, CONFIG)
    assert where(items) == [
        ("range", 5, 15, "focus.items[1].radius"),
        ("type", 6, 12, "focus.items[1].ttl"),
    ]
    assert isinstance(value, dict)
    assert value["focus"]["items"][1] == {"radius": s.INVALID, "ttl": s.INVALID}


def test_odd_keys_are_bracketed_in_key_paths() -> None:
    _, items = run("'a.b': x\n", s.MapOf(s.Int()), "types")
    assert where(items) == [("type", 1, 8, 'types["a.b"]')]


def test_every_problem_is_reported_at_once() -> None:
    text = (
        "focus:\n"
        "  item: {radius: abc, ttl: 0, mode: mid, colour: red}\n"
        "  weights: {Robot: 1, wall: heavy}\n"
        "  enabled: 1\n"
        "  extra: 2\n"
    )
    _, items = run(text, CONFIG)
    assert where(items) == [
        ("type", 2, 18, "focus.item.radius"),
        ("range", 2, 28, "focus.item.ttl"),
        ("enum", 2, 37, "focus.item.mode"),
        ("unknown-key", 2, 42, "focus.item.colour"),
        ("pattern", 3, 13, "focus.weights.Robot"),
        ("type", 3, 29, "focus.weights.wall"),
        ("type", 4, 12, "focus.enabled"),
        ("unknown-key", 5, 3, "focus.extra"),
    ]


def test_one_of_takes_the_first_match_and_reports_well() -> None:
    size = s.OneOf(s.Float(min=0), s.List(s.Float(min=0), min_len=2, max_len=2))
    assert run("2", size) == (2.0, [])
    assert run("[1, 2]", size) == ([1.0, 2.0], [])
    _, items = run("big", size, "size")
    assert [(d.code, d.message) for d in items] == [
        ("type", "expected float or list of float, got str 'big'")
    ]
    # The list alternative got past its type check, so its errors are the useful ones.
    _, items = run("[1, x]", size, "size")
    assert where(items) == [("type", 1, 5, "size[1]")]


def test_tagged_union_picks_the_variant_by_its_tag() -> None:
    shape = s.Tagged(
        "type",
        {
            "circle": s.Map({"r": s.Field(s.Float(), required=True)}),
            "box": s.Map({"w": s.Field(s.Float()), "h": s.Field(s.Float())}),
        },
        name="shape",
    )
    assert run("{type: box, w: 1}", shape) == ({"w": 1.0, "type": "box"}, [])
    _, items = run("{type: box, r: 1}", shape, "s")
    assert where(items) == [("unknown-key", 1, 13, "s.r")]
    _, items = run("{r: 1}", shape, "s")
    assert where(items) == [("missing-key", 1, 1, "s.type")]
    _, items = run("{type: circel}", shape, "s")
    assert [(d.code, d.hint) for d in items] == [("enum", "did you mean 'circle'?")]


def test_custom_hook_reports_its_own_codes() -> None:
    def positive_pair(n: Node, sink: Diagnostics, key_path: str) -> object:
        pair = s.List(s.Float(), min_len=2, max_len=2).check(n, sink, key_path)
        if pair is s.INVALID:
            return s.INVALID
        if pair[0] > pair[1]:
            sink.error(n.mark, "bounds-order", "lower bound above upper bound", key_path=key_path)
            return s.INVALID
        return tuple(pair)

    spec = s.Map({"bounds": s.Field(s.Custom(positive_pair, name="bounds"))})
    assert run("bounds: [1, 2]", spec) == ({"bounds": (1.0, 2.0)}, [])
    _, items = run("bounds: [3, 2]", spec)
    assert where(items) == [("bounds-order", 1, 9, "bounds")]
    _, items = run("bounds: [3]", spec)
    assert where(items) == [("length", 1, 9, "bounds")]


def test_any_accepts_everything() -> None:
    assert run("{a: [1, null]}", s.Any) == ({"a": [1, None]}, [])


def test_json_schema_shape() -> None:
    doc = s.json_schema(CONFIG, title="mapfocus config")
    json.dumps(doc)  # must be serialisable as it is
    assert doc["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert doc["title"] == "mapfocus config"
    assert doc["required"] == ["focus"] and doc["additionalProperties"] is False
    focus = doc["properties"]["focus"]
    item = focus["properties"]["item"]
    assert item["title"] == "item" and item["description"] == "one focus item"
    assert item["properties"]["radius"] == {
        "type": "number",
        "minimum": 0,
        "description": "reach in metres",
    }
    assert item["properties"]["ttl"] == {
        "type": "integer",
        "minimum": 1,
        "description": "lifetime in ticks",
        "default": 5,
    }
    assert item["properties"]["mode"] == {"type": "string", "enum": ["near", "far"]}
    assert focus["properties"]["items"] == {"type": "array", "items": item}
    assert focus["properties"]["weights"] == {
        "type": "object",
        "additionalProperties": {"type": "number"},
        "propertyNames": {"pattern": "^(?:[a-z_]+)$"},
    }
    assert focus["properties"]["enabled"] == {"type": "boolean", "default": True}


def test_json_schema_of_combinators() -> None:
    assert s.OneOf(s.Int(), s.Null).to_json_schema() == {
        "anyOf": [{"type": "integer"}, {"type": "null"}]
    }
    tagged = s.Tagged("type", {"circle": s.Map({"r": s.Field(s.Float(), required=True)})})
    (variant,) = tagged.to_json_schema()["oneOf"]
    assert variant["properties"]["type"] == {"const": "circle"}
    assert variant["required"] == ["type", "r"]
    custom = s.Custom(lambda n, d, p: 1, json={"type": "string", "format": "uri"}, doc="a link")
    assert custom.to_json_schema() == {"type": "string", "format": "uri", "description": "a link"}
    assert s.Any.to_json_schema() == {}


def test_schema_construction_errors_are_programmer_errors() -> None:
    with pytest.raises(ValueError):
        s.Field(s.Int(), required=True, default=1)
    with pytest.raises(ValueError):
        s.OneOf()
    with pytest.raises(Exception):  # noqa: B017 - re.error is what re raises
        s.Str(pattern="(")
