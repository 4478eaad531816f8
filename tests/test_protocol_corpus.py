"""The corpus of wrong protocol files (issue 11, declarative protocols).

Each file of ``tests/data/protocols/`` is a small behaviour file -- a valid
protocol ``ping`` and a CB ``PAIR`` that uses it, importing
``rules/messages.yaml`` (or ``lib/talk.yaml``) -- with ONE semantic mistake
in the protocol or in the CB's ``protocol:`` use, written in its first
line. Its located diagnostics are golden (``expected.txt``); every file
fails validation, without a traceback, and together the files cover every
``protocol-*`` code the sources emit.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from helpers import rule_corpus

from mapfocus.cli import main
from mapfocus.diagnostics import Diagnostics
from mapfocus.lang.rules import check_rules

ROOT = Path(__file__).resolve().parents[1]
_CORPUS = rule_corpus("protocols", "tests/test_protocol_corpus.py")
CORPUS, CASES = _CORPUS.folder, _CORPUS.cases
#: The sources whose protocol diagnostics the corpus must cover.
SOURCES = (ROOT / "mapfocus" / "lang" / "protocolspec.py",
           ROOT / "mapfocus" / "lang" / "behaviourfiles.py")
#: Codes besides ``protocol-*`` that a protocol or a CB's protocol use gives.
OTHER_CODES = frozenset({
    "unknown-message", "message-unknown-field", "message-missing-field", "message-field-type",
    "expr-type", "unknown-variable", "cond-unknown-message-field", "cond-unknown-name",
    "unknown-protocol", "unknown-role", "cb-protocol-role", "cb-recruit-replaced",
    "cb-abort-mate-lost", "duplicate-protocol",
})
#: The files whose one mistake rightly gives more than one diagnostic, and why.
MORE_THAN_ONE = {
    # the warning alone would validate: a real error beside it makes the file fail
    "no-silence-and-unknown-state.yaml": ["protocol-no-silence", "protocol-unknown-state"],
    # the misspelt send no longer sends dismiss, which the answerer waits for
    "send-unknown-message.yaml": ["unknown-message", "protocol-never-sent"],
    "unknown-action.yaml": ["protocol-action", "protocol-never-sent"],
}
_CODE = re.compile(r"(?:error|warning)\[([a-z-]+)\]")


_diagnostics, _golden = _CORPUS.diagnostics, _CORPUS.golden


def _codes(lines: list[str]) -> list[str]:
    return [m.group(1) for line in lines if (m := _CODE.search(line))]


@pytest.mark.parametrize("case", CASES)
def test_golden_each_wrong_file_gives_exactly_its_located_diagnostics(case: str) -> None:
    got = _diagnostics(case)
    assert got, f"{case} validates"
    assert got == _golden()[case]
    assert all(line.startswith(case) for line in got)


@pytest.mark.parametrize("case", CASES)
def test_one_mistake_gives_one_diagnostic(case: str) -> None:
    """No cascade: a wrong initial state is no dead end elsewhere, an old
    ``recruit:`` is not also an unknown key, a badly valued parameter is
    still declared, an unknown ``$param`` is reported where it is written."""
    codes = _codes(_diagnostics(case))
    if case in MORE_THAN_ONE:
        assert codes == MORE_THAN_ONE[case]
    else:
        assert len(codes) == 1, codes


@pytest.mark.parametrize("case", CASES)
def test_each_file_fails_validation(case: str) -> None:
    sink = Diagnostics()
    rules = check_rules(CORPUS / case, sink)
    assert rules is None or sink.has_errors


@pytest.mark.parametrize("case", CASES)
def test_mapfocus_validate_exits_1_without_traceback(
        case: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(CORPUS)
    assert main(["validate", case]) == 1
    out, err = capsys.readouterr()
    assert out == "" and "Traceback" not in err
    assert err.splitlines()[:-1] == _golden()[case]


def test_the_corpus_is_large_enough() -> None:
    assert len(CASES) >= 24


def test_the_corpus_covers_every_protocol_code_of_the_sources() -> None:
    in_sources = {code for src in SOURCES
                  for code in re.findall(r'"(protocol-[a-z-]+)"', src.read_text())}
    assert "protocol-no-exit" in in_sources  # the grep still finds them
    covered = {code for lines in _golden().values() for code in _codes(lines)}
    assert in_sources | OTHER_CODES <= covered, sorted((in_sources | OTHER_CODES) - covered)


def test_the_base_without_its_mistake_is_valid() -> None:
    """What every case changes once: the protocol and the CB that uses it validate."""
    text = (CORPUS / "unknown-state-goto.yaml").read_text().replace("goto: idel", "goto: idle")
    sink = Diagnostics()
    assert check_rules(CORPUS / "base.yaml", sink, text=text) is not None
    assert not sink.items, [d.format() for d in sink.items]


def test_cb_needs_protocol_message_has_balanced_braces(tmp_path: Path) -> None:
    text = (CORPUS / "cb-recruit.yaml").read_text().replace(
        "    recruit: {by: leader, call: help_call}\n", "    protocol: ping\n")
    sink = Diagnostics()
    check_rules(CORPUS / "base.yaml", sink, text=text)
    (d,) = sink.items
    assert d.code == "type"
    assert d.message.count("{") == d.message.count("}")
