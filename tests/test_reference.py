"""The reference (issue 11, point 8): ``mapfocus primitives`` prints every
action, condition function, locality metric and message kind with its whole
description, and ``docs/reference.md`` is its Markdown output, kept current."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mapfocus.cli import main
from mapfocus.lang.plugins import Plugins
from mapfocus.lang.reference import load_messages

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "reference.md"
REGENERATE = "mapfocus primitives --builtin --markdown > docs/reference.md"


def _flat(text: str) -> str:
    return " ".join(text.split())


def _out(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    assert main(["primitives", *args]) == 0
    return capsys.readouterr().out


def test_the_reference_page_is_the_commands_output(capsys: pytest.CaptureFixture[str]) -> None:
    live = _out(capsys, "--builtin", "--markdown")
    committed = PAGE.read_text(encoding="utf-8") if PAGE.is_file() else ""
    assert committed == live, (
        f"docs/reference.md is not the output of '{REGENERATE}' (a primitive, its "
        f"description or a message declaration changed): regenerate it with '{REGENERATE}' "
        "(from the repository's root) and commit it")


def test_primitives_prints_every_primitive_and_message_whole(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    out = _out(capsys)
    assert max(len(line) for line in out.splitlines()) <= 80
    flat = _flat(out)
    plugins = Plugins.default()
    for title in ("actions:", "condition functions:", "locality metrics:",
                  "messages (mapfocus/data/messages.yaml):"):
        assert f"\n{title}\n" in f"\n{out}", title
    for name, manifest in plugins.actions.items():
        assert _flat(f"{name}: {manifest.doc}") in flat, name
        for pname, param in manifest.params.items():
            assert f"{pname}: {param.kind}" in flat, (name, pname)
            assert _flat(param.doc) in flat, (name, pname)
    for name, fn in plugins.conditions.items():
        assert _flat(f"{name}: {fn.doc}") in flat, name
        assert f"{name}(" in flat and f") -> {fn.returns}" in flat, name
    for name in plugins.metrics.names():
        assert _flat(f"{name}: {plugins.metrics.doc(name)}") in flat, name
        for pname, param in (plugins.metrics.spec(name) or {}).items():
            assert f"{pname}: {param.kind} (" in flat and _flat(param.doc) in flat, (name, pname)
    messages = load_messages([], plugins)
    assert messages  # the handshake's, at least
    for name, mtype in messages.items():
        assert _flat(f"{name}: {mtype.doc}") in flat, name
        fields = ", ".join(f"{f}: {spec.kind}" for f, spec in mtype.fields.items())
        assert _flat(f"fields: {fields or '(none)'}") in flat, name


def test_primitives_lists_the_messages_of_the_rule_files_named(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rules = tmp_path / "r.yaml"
    rules.write_text("version: 1\nkind: rules\nmessages:\n  ping:\n    doc: are you there?\n"
                     "    fields: {seq: int, where: point}\n")
    out = _out(capsys, str(rules))
    assert f"messages ({rules}):" in out
    assert "  ping: are you there?\n      fields: seq: int, where: point" in out
    assert "help_call" not in out  # the package's declarations are the default only
    rows = json.loads(_out(capsys, "--json", str(rules)))
    assert [r for r in rows if r["kind"] == "message"] == [
        {"name": "ping", "kind": "message", "doc": "are you there?",
         "fields": {"seq": "int", "where": "point"}}]
    assert {r["kind"] for r in rows} == {"action", "function", "metric", "message"}


def test_primitives_on_an_invalid_rule_file_reports_it_located(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rules = tmp_path / "r.yaml"
    rules.write_text("version: 1\nkind: rules\nmesages: {}\n")
    assert main(["primitives", str(rules)]) == 1
    assert f"{rules}:3:1: error[unknown-key]" in capsys.readouterr().err


def test_the_markdown_page_has_a_section_per_kind_and_a_heading_per_primitive(
        capsys: pytest.CaptureFixture[str]) -> None:
    page = _out(capsys, "--builtin", "--markdown")
    plugins = Plugins.builtin()
    for section in ("## Actions", "## Condition functions", "## Locality metrics",
                    "## Messages"):
        assert f"\n{section}\n" in page
    names = [*plugins.actions.names(), *plugins.conditions.names(), *plugins.metrics.names(),
             *load_messages([], plugins)]
    for name in names:
        assert f"\n### `{name}`\n" in page, name
    assert "| `speed` | float | `0.3` | >= 0 | m/s |" in page  # wander's, in its table
    assert "\n\n\n" not in page and page.endswith("\n") and not page.endswith("\n\n")
