"""A mistake inside a condition is reported at its exact line:col, wherever the rules came from.

The YAML loader keeps each scalar's source (:class:`~mapfocus.lang.yamlsource.SourceSpan`),
so the position of a mistake behind escapes, after an anchor or on a block
scalar's second line is computed from the node alone: the same for rules
given as text (:func:`load_rules_text`, no file on disk) as for a file, and
never from some other file of the same name in the current directory.
Expected positions are found by searching the rule text itself.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from hypothesis import assume, given
from hypothesis import strategies as st

from mapfocus.diagnostics import Diagnostic, Diagnostics, Mark
from mapfocus.errors import ConfigError
from mapfocus.lang.conditions import compile_condition
from mapfocus.lang.conditions.locations import quoted_column
from mapfocus.lang.rules import check_rules, compile_expression, load_rules, load_rules_text
from mapfocus.lang.yamlsource import ScalarNode, load_yaml_text
from mapfocus.model.objecttypes import ObjectType, TypeRegistry

# Each named condition holds one mistake: the typo after the '@' of its comment.
RULES = """\
version: 1
kind: rules
conditions:
  # YAML escapes (\\" and \\x41) before the typo: @hoding
  double: "me.behaviour == \\"\\x41\\" and me.hoding == none"
  # doubled single quotes: @holdin
  single: 'me.behaviour == ''it'' and me.holdin == none'
  # an anchor before the quote: @partnr
  anchored: &cond "me.behaviour == \\"b\\" and me.partnr == none"
  # the second line of a literal block: @itme
  block: |
    me.holding == none and
      any itme where distance < 0.2
  # an explicit indentation indicator, first line indented more: @itm
  explicit: |2
      me.holding == none and
    any itm where distance < 0.2
  # a folded block on one line: @behavior
  folded: >-
    me.behavior == none
"""


def expected(text: str) -> set[tuple[int, int]]:
    """(line, col) of each typo named in a comment, searched in ``text`` itself."""
    lines = text.splitlines()
    typos = [line.split("@")[1] for line in lines if line.lstrip().startswith("#")]
    found = set()
    for typo in typos:
        (where,) = [(n, m.start() + 1) for n, line in enumerate(lines, 1)
                    if not line.lstrip().startswith("#")
                    for m in re.finditer(rf"\b{typo}\b", line)]
        found.add(where)
    return found


def positions(items: list[Diagnostic], path: str) -> set[tuple[int, int]]:
    assert {d.code for d in items} == {"cond-unknown-attribute", "cond-unknown-type"}
    assert all(d.mark.path == path for d in items)
    return {(d.mark.line, d.mark.col) for d in items}


def test_the_corpus_finds_one_typo_per_condition() -> None:
    assert len(expected(RULES)) == 6


@pytest.mark.parametrize("newline", ["\n", "\r\n"], ids=["lf", "crlf"])
def test_rules_from_text_get_exact_positions(newline: str) -> None:
    text = RULES.replace("\n", newline)
    with pytest.raises(ConfigError) as info:
        load_rules_text(text, name="inline.yaml")
    assert positions(info.value.diagnostics, "inline.yaml") == expected(RULES)


def test_rules_from_a_file_get_the_same_positions(tmp_path: Path) -> None:
    path = tmp_path / "rules.yaml"
    path.write_text(RULES, encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_rules(path)
    assert positions(info.value.diagnostics, str(path)) == expected(RULES)


def test_a_different_file_of_the_same_name_is_never_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # A stale copy on disk, shifted by a line and by columns: reading it (as the
    # loader once did for quoted and block scalars) would move every column.
    stale = "# stale\n" + RULES.replace(": ", ":    ")
    (tmp_path / "rules.yaml").write_text(stale, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    sink = Diagnostics()
    check_rules("rules.yaml", sink, text=RULES)
    assert positions(sink.items, "rules.yaml") == expected(RULES)


def test_a_node_made_in_code_falls_back_to_the_documented_rule() -> None:
    # No source kept: the mark, style and default block indentation place it.
    node = ScalarNode(Mark("made.yaml", 4, 9), 'me.behaviour == "a" and me.hoding == none',
                      style='"')
    sink = Diagnostics()
    assert compile_expression(str(node.value), node, "conditions.x", TypeRegistry(), sink) is None
    (d,) = sink.items
    assert (d.mark.line, d.mark.col) == (4, 9 + 1 + str(node.value).index("hoding"))


# -- the quoted-scalar walk, against PyYAML itself -------------------------------------------
QUOTED_TEXT = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=40)


@given(QUOTED_TEXT, st.sampled_from(['"', "'"]))
def test_quoted_column_stands_where_pyyaml_reads_the_character(value: str, style: str) -> None:
    text = yaml.safe_dump({"k": value}, default_style=style, width=10_000, allow_unicode=True)
    node = load_yaml_text(text).get("k")  # type: ignore[union-attr]
    assert isinstance(node, ScalarNode) and node.span is not None
    source = node.span.text
    # PyYAML writes some line breaks (\x85) into single quotes where they read
    # back as spaces; only a faithful scalar on one line tests the walk.
    assume(node.value == value and node.style == style and len(source.splitlines()) == 1)
    for k in range(len(value) + 1):
        col = quoted_column(source, style, k)
        assert col is not None
        # The source before the column, closed, is exactly the first k characters.
        assert yaml.safe_load(source[:col] + style) == value[:k]


@given(st.lists(st.sampled_from(["a", " ", "'", '"', "\\", "\t", "é", "x\\\\n"]), max_size=20))
def test_a_diagnostic_after_any_escapes_points_at_the_name(parts: list[str]) -> None:
    literal = "".join(parts).replace("\\", "\\\\").replace('"', '\\"').replace("\t", "\\t")
    condition = f'me.behaviour == "{literal}" and any itme'
    text = yaml.safe_dump({"when": condition}, default_style='"', width=10_000,
                          allow_unicode=True)
    node = load_yaml_text(text, "w.yaml").get("when")
    assert isinstance(node, ScalarNode) and node.span is not None
    assume("\n" not in node.span.text)
    sink = Diagnostics()
    compile_condition(condition, origin=node.span.mark, style='"', source=node.span.text,
                      types=TypeRegistry({"item": ObjectType("item")}), diagnostics=sink)
    (d,) = sink.items
    line = text.splitlines()[d.mark.line - 1]
    assert line[d.mark.col - 1:].startswith("itme")
