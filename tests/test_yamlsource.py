"""Tests of the YAML loader: one per requirement, a malformed-input corpus, properties."""

from __future__ import annotations

import functools
import os
import re
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from mapfocus.diagnostics import Diagnostic, Diagnostics, Mark
from mapfocus.errors import ConfigError
from mapfocus.lang.yamlsource import (
    DEFAULT_LIMITS,
    Limits,
    MapNode,
    Node,
    ScalarNode,
    SeqNode,
    SourceSpan,
    core_number,
    load_yaml,
    load_yaml_text,
    to_python,
)

CORPUS = Path(__file__).parent / "data" / "yaml"
GOLDEN = CORPUS / "expected.txt"
BOOL_HINT = "write true or false, or quote it if you mean the string"


def load(
    text: str | bytes, limits: Limits = DEFAULT_LIMITS
) -> tuple[Node | None, list[Diagnostic]]:
    sink = Diagnostics()
    node = load_yaml("t.yaml", text=text, limits=limits, diagnostics=sink)
    return node, sink.items


def where(items: list[Diagnostic]) -> list[tuple[str, int, int]]:
    """``(code, line, col)`` of each diagnostic, the shape most tests assert."""
    return [(d.code, d.mark.line, d.mark.col) for d in items]


def fails(text: str | bytes, limits: Limits = DEFAULT_LIMITS) -> list[Diagnostic]:
    node, items = load(text, limits)
    assert node is None, "a file with errors must load as None"
    assert items, "a failed load must say why"
    return items


def test_loads_a_valid_document_like_safe_load() -> None:
    text = "a: 1\nb: 2.5\nc: true\nd: ~\ne: text\nf: 0x1F\ng: 1_000\nh: .inf\ni: '7'\n"
    node, items = load(text)
    assert items == []
    assert node is not None
    # ... but for 1_000, a YAML 1.1 int and a YAML 1.2 string (tests/test_yaml12_numbers.py).
    assert to_python(node) == {**yaml.safe_load(text), "g": "1_000"}


def test_scalar_nodes_carry_tag_and_style() -> None:
    node = load_yaml_text("plain: 1\nsingle: 'x'\ndouble: \"y\"\nblock: |\n  z\n")
    assert isinstance(node, MapNode)
    styles = {key: value.style for key, value in node.items() if isinstance(value, ScalarNode)}
    assert styles == {"plain": None, "single": "'", "double": '"', "block": "|"}
    plain = node.get("plain")
    assert isinstance(plain, ScalarNode)
    assert plain.tag == "tag:yaml.org,2002:int"


def test_every_mark_points_at_its_node() -> None:
    text = (
        "robot: scout\n"  # 1
        "sensors:\n"  # 2
        "  - name: lidar\n"  # 3
        "    range: 12.5\n"  # 4
        "  - name: cam\n"  # 5
        'tags: [a, "b"]\n'  # 6
    )
    root = load_yaml_text(text)
    assert isinstance(root, MapNode)
    seen: list[tuple[object, int, int]] = []

    def walk(node: Node) -> None:
        seen.append((_label(node), node.mark.line, node.mark.col))
        if isinstance(node, SeqNode):
            for item in node.items:
                walk(item)
        elif isinstance(node, MapNode):
            for key, value in node.entries:
                walk(key)
                walk(value)

    walk(root)
    assert seen == [
        ("map", 1, 1),
        ("robot", 1, 1),
        ("scout", 1, 8),
        ("sensors", 2, 1),
        ("seq", 3, 3),
        ("map", 3, 5),
        ("name", 3, 5),
        ("lidar", 3, 11),
        ("range", 4, 5),
        (12.5, 4, 12),
        ("map", 5, 5),
        ("name", 5, 5),
        ("cam", 5, 11),
        ("tags", 6, 1),
        ("seq", 6, 7),
        ("a", 6, 8),
        ("b", 6, 11),
    ]


def _label(node: Node) -> object:
    if isinstance(node, ScalarNode):
        return node.value
    return "seq" if isinstance(node, SeqNode) else "map"


def test_map_node_helpers() -> None:
    node = load_yaml_text("radius: 2\nfov: 90\n")
    assert isinstance(node, MapNode)
    assert node.keys() == ["radius", "fov"]
    assert "fov" in node and "ttl" not in node
    fov = node.get("fov")
    assert isinstance(fov, ScalarNode) and fov.value == 90
    key = node.key_node("fov")
    assert key is not None and (key.mark.line, key.mark.col) == (2, 1)
    assert node.get("ttl") is None and node.key_node("ttl") is None


def test_reads_the_file_from_disk(tmp_path: Path) -> None:
    path = tmp_path / "robot.yaml"
    path.write_text("name: scout\n", encoding="utf-8")
    sink = Diagnostics()
    node = load_yaml(path, diagnostics=sink)
    assert node is not None and to_python(node) == {"name": "scout"}
    assert load_yaml(str(path), diagnostics=sink) is not None
    assert sink.items == []


# -- tags -------------------------------------------------------------------


def test_python_tag_is_an_error() -> None:
    items = fails("a: 1\ncmd: !!python/object/apply:os.system [ls]\n")
    assert where(items) == [("yaml-tag", 2, 6)]
    assert "never builds Python objects" in items[0].message


def test_unknown_tags_are_errors() -> None:
    items = fails("a: !foo x\nb: !!binary aGk=\nc: !!set {x}\nd: !!timestamp 2001-01-01\n")
    assert where(items) == [("yaml-tag", line, 4) for line in (1, 2, 3, 4)]


def test_standard_tags_are_honoured() -> None:
    node = load_yaml_text("a: !!str 12\nb: !!float 1\nc: !!int '7'\nd: !!null ''\ne: !!seq [1]\n")
    assert to_python(node) == {"a": "12", "b": 1.0, "c": 7, "d": None, "e": [1]}


def test_tag_on_the_wrong_kind_of_node_is_an_error() -> None:
    assert where(fails("a: !!seq x\nb: !!map [1]\n")) == [("yaml-tag", 1, 4), ("yaml-tag", 2, 4)]


def test_value_that_does_not_fit_its_tag_is_an_error() -> None:
    assert where(fails("a: !!int abc\nb: !!bool maybe\n")) == [
        ("yaml-tag-value", 1, 4),
        ("yaml-tag-value", 2, 4),
    ]


# -- depth ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "col"),
    [
        ("[" * 5000 + "]" * 5000, 65),
        ("[" * 5000, 65),  # unclosed: the depth limit still comes first
        ("a: {" * 5000 + "}" * 5000, 4 * 63 + 4),
    ],
    ids=["flow-seq", "unclosed-seq", "flow-map"],
)
def test_5000_deep_nesting_stops_at_the_depth_limit(text: str, col: int) -> None:
    start = time.perf_counter()
    assert where(fails(text)) == [("yaml-depth", 1, col)]
    assert time.perf_counter() - start < 2.0


def test_deep_block_nesting_stops_at_the_depth_limit() -> None:
    text = "".join("  " * level + "a:\n" for level in range(100))
    assert where(fails(text)) == [("yaml-depth", 65, 129)]


def test_composer_is_not_recursive() -> None:
    # PyYAML's own composer dies here; ours only stops when asked to.
    depth = 3 * sys.getrecursionlimit()
    text = "a: {" * depth + "}" * depth
    with pytest.raises(RecursionError):
        yaml.safe_load(text)
    node, items = load(text, Limits(max_depth=depth + 1))
    assert items == [] and isinstance(node, MapNode)


def test_depth_counts_through_aliases() -> None:
    text = "a: &a " + "[" * 40 + "]" * 40 + "\nb: " + "[" * 30 + "*a" + "]" * 30 + "\n"
    assert where(fails(text)) == [("yaml-depth", 2, 34)]


# -- keys -------------------------------------------------------------------


def test_duplicate_key_names_the_key_and_first_line() -> None:
    items = fails("a: 1\nb: 2\na: 3\n")
    assert where(items) == [("yaml-duplicate-key", 3, 1)]
    assert items[0].message == "duplicate key 'a' (first defined on line 1)"


def test_quoted_and_plain_spellings_of_a_key_are_duplicates() -> None:
    assert where(fails("a: 1\n'a': 2\n")) == [("yaml-duplicate-key", 2, 1)]


@pytest.mark.parametrize("word", ["yes", "No", "on", "OFF", "Yes", "NO"])
def test_yaml11_bool_words_are_ambiguous(word: str) -> None:
    items = fails(f"flag: {word}\n")
    assert where(items) == [("yaml-ambiguous-bool", 1, 7)]
    assert items[0].hint == BOOL_HINT


def test_ambiguous_bool_as_a_key() -> None:
    items = fails("name: x\non: 1\n")
    assert where(items) == [("yaml-ambiguous-bool", 2, 1)]


def test_true_false_quoted_words_and_y_n_are_fine() -> None:
    node = load_yaml_text("a: true\nb: False\nc: TRUE\nd: 'yes'\ne: \"off\"\nf: y\ng: n\n")
    assert to_python(node) == {
        "a": True,
        "b": False,
        "c": True,
        "d": "yes",
        "e": "off",
        "f": "y",
        "g": "n",
    }


@pytest.mark.parametrize(
    ("text", "col"),
    [("1: x", 1), ("null: x", 1), ("true: x", 1), ("1.5: x", 1), ("[a]: x", 1), ("{a: 1}: x", 1)],
)
def test_non_string_keys_are_errors(text: str, col: int) -> None:
    assert where(fails("ok: 0\n" + text + "\n")) == [("yaml-key-type", 2, col)]


def test_alias_to_a_collection_as_key_is_an_error() -> None:
    assert where(fails("l: &l [1]\n*l : 2\n")) == [("yaml-key-type", 2, 1)]


def test_merge_key_is_an_error() -> None:
    items = fails("base: &b {a: 1}\nd:\n  <<: *b\n  c: 2\n")
    assert where(items) == [("yaml-merge-key", 3, 3)]
    assert "not supported" in items[0].message


def test_quoted_merge_key_is_a_plain_string() -> None:
    assert to_python(load_yaml_text("'<<': 1\nx: <<\n")) == {"<<": 1, "x": "<<"}


# -- aliases ----------------------------------------------------------------


def test_aliases_share_the_target_node() -> None:
    node = load_yaml_text("base: &b {speed: 1}\nrover: *b\n")
    assert isinstance(node, MapNode)
    assert node.get("rover") is node.get("base")
    assert to_python(node) == {"base": {"speed": 1}, "rover": {"speed": 1}}


def test_too_many_aliases() -> None:
    text = "a: &a 1\nb: [" + ", ".join(["*a"] * 101) + "]\n"
    assert where(fails(text)) == [("yaml-alias-limit", 2, 5 + 4 * 100)]


def test_billion_laughs_is_stopped_quickly() -> None:
    start = time.perf_counter()
    items = fails((CORPUS / "alias-bomb.yaml").read_bytes())
    assert [d.code for d in items] == ["yaml-node-limit"]
    assert time.perf_counter() - start < 1.0


def test_node_limit_counts_alias_expansion() -> None:
    text = "a: &a [1, 2, 3]\nb: [*a, *a]\n"  # root, a, [1, 2, 3]: 6; b, [..]: 8; each *a: 4
    assert load(text, Limits(max_nodes=16))[0] is not None
    assert where(fails(text, Limits(max_nodes=15))) == [("yaml-node-limit", 2, 9)]


def test_undefined_and_recursive_aliases_are_errors() -> None:
    assert where(fails("a: *nope\nb: &r [*r]\n")) == [("yaml-alias", 1, 4), ("yaml-alias", 2, 8)]


def test_redefined_anchor_is_an_error() -> None:
    assert where(fails("a: &x 1\nb: &x 2\n")) == [("yaml-anchor", 2, 4)]


# -- size and encoding ------------------------------------------------------


def test_oversized_input_is_refused_before_parsing() -> None:
    # Unparseable on purpose: the size check must win.
    text = "[" * (DEFAULT_LIMITS.max_bytes + 1)
    assert where(fails(text)) == [("yaml-too-large", 1, 1)]


def test_oversized_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "big.yaml"
    path.write_text("a: 12345678901\n", encoding="utf-8")
    sink = Diagnostics()
    assert load_yaml(path, limits=Limits(max_bytes=10), diagnostics=sink) is None
    assert where(sink.items) == [("yaml-too-large", 1, 1)]


def test_overlong_scalar_is_an_error() -> None:
    assert where(fails("a: " + "x" * 50, Limits(max_scalar_len=40))) == [
        ("yaml-scalar-too-long", 1, 4)
    ]


def test_nul_bytes_mean_not_text() -> None:
    items = fails(b"a: \x00\x01\n")
    assert where(items) == [("yaml-not-text", 1, 1)]
    assert "binary" in items[0].message


def test_non_utf8_bytes_mean_not_text() -> None:
    items = fails("a: caf\xe9\n".encode("latin-1"))
    assert where(items) == [("yaml-not-text", 1, 1)]
    assert items[0].message == "file is not UTF-8 text (binary?)"


def test_control_character_is_reported_where_it_is() -> None:
    assert where(fails("a: 1\nb: x\x01y\n")) == [("yaml-not-text", 2, 5)]


def test_utf8_bom_is_stripped() -> None:
    node, items = load(b"\xef\xbb\xbfname: caf\xc3\xa9\n")
    assert items == [] and node is not None
    assert to_python(node) == {"name": "café"}


@pytest.mark.parametrize("text", ["", "\n\n", "# only\n  # comments\n"])
def test_empty_file(text: str) -> None:
    items = fails(text)
    assert where(items) == [("yaml-empty", 1, 1)]
    assert items[0].message == "file holds no YAML document"


def test_second_document_is_an_error() -> None:
    assert where(fails("a: 1\n---\nb: 2\n")) == [("yaml-multi-doc", 2, 1)]


def test_explicit_single_document_is_fine() -> None:
    assert to_python(load_yaml_text("---\na: 1\n...\n")) == {"a": 1}


# -- syntax errors ------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "line", "col"),
    [
        ("a:\n\tb: 1\n", 2, 1),  # tab indentation
        ("a: [1, 2\nb: 3\n", 2, 2),  # unclosed bracket
        ("a:\n  b: 1\n c: 2\n", 3, 2),  # bad indentation
        ("a: b: c\n", 1, 5),
        ("k: 'open\n", 2, 1),  # unterminated quote
    ],
    ids=["tab", "unclosed", "indent", "nested-colon", "quote"],
)
def test_syntax_errors_point_at_the_problem(text: str, line: int, col: int) -> None:
    assert where(fails(text)) == [("yaml-syntax", line, col)]


def test_tab_error_hints_at_spaces() -> None:
    (item,) = fails("a:\n\tb: 1\n")
    assert item.hint is not None and "spaces" in item.hint


def test_unmarked_yaml_error_is_reported_at_the_start(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(text: str) -> yaml.SafeLoader:
        raise yaml.YAMLError("something odd")

    monkeypatch.setattr(yaml, "SafeLoader", broken)
    items = fails("a: 1\n")
    assert where(items) == [("yaml-syntax", 1, 1)]
    assert items[0].message == "something odd"


@pytest.mark.parametrize("name", ["missing.yaml", "."])
def test_unreadable_file(tmp_path: Path, name: str) -> None:
    sink = Diagnostics()
    assert load_yaml(tmp_path / name, diagnostics=sink) is None
    assert where(sink.items) == [("file-unreadable", 1, 1)]


def test_several_errors_in_one_file_are_all_reported() -> None:
    text = "a: 1\nb: yes\na: 2\nc: {x: 1, x: on}\nd: off\n"
    assert where(fails(text)) == [
        ("yaml-ambiguous-bool", 2, 4),
        ("yaml-duplicate-key", 3, 1),
        ("yaml-duplicate-key", 4, 11),
        ("yaml-ambiguous-bool", 4, 14),
        ("yaml-ambiguous-bool", 5, 4),
    ]


def test_load_yaml_text_raises_config_error_with_all_diagnostics() -> None:
    with pytest.raises(ConfigError) as caught:
        load_yaml_text("a: 1\na: 2\nb: no\n", name="x.yaml")
    assert where(caught.value.diagnostics) == [
        ("yaml-duplicate-key", 2, 1),
        ("yaml-ambiguous-bool", 3, 4),
    ]
    assert "x.yaml:2:1" in str(caught.value)


def test_timestamps_stay_strings() -> None:
    assert to_python(load_yaml_text("day: 2024-01-31\n")) == {"day": "2024-01-31"}


# -- the malformed-input corpus ----------------------------------------------

# Generated rather than stored: each is 10-25 kB of brackets.
GENERATED = {
    "deep-seq.yaml": "[" * 5000 + "]" * 5000,
    "deep-map.yaml": "a: {" * 5000 + "}" * 5000,
}
STORED = sorted(p.name for p in CORPUS.iterdir() if p.suffix == ".yaml")


def corpus_lines(name: str) -> list[str]:
    """``name:line:col: error[code]`` for each diagnostic of one corpus case."""
    sink = Diagnostics()
    if name in GENERATED:
        node = load_yaml(name, text=GENERATED[name], diagnostics=sink)
    else:
        node = load_yaml(CORPUS / name, diagnostics=sink)
    assert node is None
    return [f"{name}:{d.mark.line}:{d.mark.col}: {d.severity}[{d.code}]" for d in sink.items]


CASES = sorted([*STORED, *GENERATED])
GOLDEN_HEADER = [
    "# Expected diagnostics of tests/data/yaml, one line each; regenerate with",
    "# MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_yamlsource.py -k corpus",
    "# deep-*.yaml are generated by the test, not stored.",
]


@functools.cache
def golden() -> dict[str, list[str]]:
    """The expected lines by case; rewritten first when MAPFOCUS_UPDATE_GOLDEN=1."""
    if os.environ.get("MAPFOCUS_UPDATE_GOLDEN") == "1":
        body = [line for name in CASES for line in corpus_lines(name)]
        GOLDEN.write_text("\n".join(GOLDEN_HEADER + body) + "\n", encoding="utf-8")
    expected: dict[str, list[str]] = {}
    for line in GOLDEN.read_text(encoding="utf-8").splitlines():
        if line and not line.startswith("#"):
            expected.setdefault(line.split(":", 1)[0], []).append(line)
    return expected


@pytest.mark.parametrize("name", CASES)
def test_corpus_case(name: str) -> None:
    lines = corpus_lines(name)
    assert len(lines) == 1, "each corpus file shows exactly one problem"
    assert lines == golden().get(name)


def test_corpus_golden_file_has_no_stale_cases() -> None:
    assert sorted(golden()) == CASES


# -- properties ---------------------------------------------------------------

# safe_dump writes a string plain unless YAML 1.1 would read it otherwise, so
# a string that is a YAML 1.2 number (``1e3``) would come back as one: left out.
TEXT = st.text(max_size=12).filter(lambda s: core_number(s) is None)
SCALARS = (
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | TEXT
)
DATA = st.recursive(
    SCALARS,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.text(max_size=8).filter(lambda s: core_number(s) is None), inner,
                          max_size=4)
    ),
    max_leaves=24,
)


@given(DATA, st.sampled_from([False, True, None]))
@settings(max_examples=150)
def test_round_trip_matches_safe_load(data: object, flow: bool | None) -> None:
    # safe_dump quotes every string that YAML 1.1 would read as a bool, so no
    # ambiguous-bool diagnostic is expected here.
    text = yaml.safe_dump(data, default_flow_style=flow)
    node, items = load(text)
    assert items == []
    assert node is not None
    assert to_python(node) == yaml.safe_load(text)


def scalars(node: Node) -> Iterator[ScalarNode]:
    """Every scalar of the tree, keys included."""
    stack = [node]
    while stack:
        top = stack.pop()
        if isinstance(top, ScalarNode):
            yield top
        elif isinstance(top, SeqNode):
            stack.extend(top.items)
        else:
            stack.extend(n for entry in top.entries for n in entry)


def source_at(text: str, mark: Mark) -> str:
    """``text`` from ``mark`` on."""
    lines = text.splitlines(keepends=True)
    return "".join(lines[mark.line - 1:])[mark.col - 1:]


def reindented(span: SourceSpan) -> str:
    """The block scalar of ``span`` as the value of ``k``, its content moved to
    column 2 using ``span.indent``: it reads back the same only if the indent is right."""
    assert span.indent is not None
    header, *content = span.text.splitlines()
    header = re.sub(r"[1-9]", "2", header)  # an explicit indicator, now relative to 'k'
    return "\n".join([f"k: {header}", *("  " + line[span.indent:] for line in content)]) + "\n"


@given(DATA, st.sampled_from([None, "'", '"', "|", ">"]), st.sampled_from([False, True, None]))
@settings(max_examples=150)
def test_every_scalar_keeps_its_exact_source(data: object, style: str | None,
                                             flow: bool | None) -> None:
    # default_style also tags non-strings (!!int |-), so anchors and tags are
    # skipped too; width=20 folds long scalars over several lines.
    text = yaml.safe_dump(data, default_style=style, default_flow_style=flow, width=20,
                          allow_unicode=True)
    node, items = load(text)
    assert items == [] and node is not None
    for scalar in scalars(node):
        span = scalar.span
        assert span is not None and span.mark.path == "t.yaml"
        assert source_at(text, span.mark).startswith(span.text)
        if not isinstance(scalar.value, str):
            continue  # tagged: the span (without its tag) reads as a string
        if scalar.style in ("|", ">") and scalar.value.strip("\n"):
            rebuilt = load_yaml_text(reindented(span)).get("k")
            assert isinstance(rebuilt, ScalarNode) and rebuilt.value == scalar.value
        elif scalar.style in ("'", '"'):
            assert to_python(load_yaml_text(span.text)) == scalar.value


def test_spans_skip_anchors_tags_and_comments() -> None:
    text = ("a: &x !!str  # why\n  \"q\\\"\"\n"  # properties, a comment, then the scalar
            "b: !!str\r\n  |2\r\n    more\r\n   base\r\n"  # the first line keeps 2 spaces
            "c: |\n"  # empty: no content, no indentation
            "d: plain\n")
    node = load_yaml_text(text, "s.yaml")
    assert isinstance(node, MapNode)
    spans = {key: value.span for key, value in node.items() if isinstance(value, ScalarNode)}
    assert {k: (str(s.mark), s.text, s.indent) for k, s in spans.items() if s} == {
        "a": ("s.yaml:2:3", '"q\\""', None),
        "b": ("s.yaml:4:3", "|2\r\n    more\r\n   base\r\n", 2),
        "c": ("s.yaml:7:4", "|\n", None),
        "d": ("s.yaml:8:4", "plain", None),
    }
    assert node.get("b").value == "  more\n base\n"  # type: ignore[union-attr]
    # The node's own mark stays where its properties start.
    assert str(node.key_node("a").mark) == "s.yaml:1:1"  # type: ignore[union-attr]
    a = node.get("a")
    assert isinstance(a, ScalarNode) and str(a.mark) == "s.yaml:1:4"


def test_spans_take_no_part_in_comparing_nodes() -> None:
    loaded = load_yaml_text("k: v\n", "e.yaml").get("k")
    made = ScalarNode(Mark("e.yaml", 1, 4), "v")
    assert loaded == made and hash(loaded) == hash(made) and repr(loaded) == repr(made)
    assert made.span is None and loaded is not None and loaded.span is not None  # type: ignore[union-attr]


# Pieces of YAML syntax, so random strings reach deep into the scanner and parser.
TOKENS = [*"[]{}:,-?&*!|>'\"#%@` ~<=.\t\n", *"abcxyz01", "yes", "on", "!!int", "\x00", "\x85", "é"]
YAMLISH = st.lists(st.sampled_from(TOKENS), max_size=40).map("".join)


@given(st.one_of(YAMLISH, st.binary(max_size=40)))
@settings(max_examples=300)
def test_arbitrary_input_never_raises(text: str | bytes) -> None:
    node, items = load(text)
    assert (node is None) == bool(items)
    for item in items:
        assert item.mark.line >= 1 and item.mark.col >= 1
