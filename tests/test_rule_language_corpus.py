"""The behaviour and selector language: a corpus of invalid files, its golden output, the CLI.

``tests/data/language`` holds small, realistic behaviour files (``kind:
behaviours``: LLBs, HLBs, CBs) and rule files with a ``selector:`` section,
each with one main mistake; ``several-errors-*.yaml`` and
``with-yes-no.yaml`` hold several on purpose. Files that need message types
import ``../../../rules/messages.yaml``; selector files import the shipped
``../../../behaviours/foraging.yaml``. ``expected.txt`` is the exact output
of validating each file on its own from inside the corpus folder;
regenerate it with::

    MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_rule_language_corpus.py -k golden

and review the diff by eye. Library bugs the corpus shows are marked
``xfail(strict=True)`` with the reason; their golden entries hold what the
library prints today (for a crash: what it reported before crashing).
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import re
from pathlib import Path
from typing import NamedTuple

import pytest
from helpers import golden_file, run_cli

from mapfocus.cli import main
from mapfocus.diagnostics import Diagnostic, Diagnostics, Mark
from mapfocus.lang.rules import check_rules
from mapfocus.lang.validate import validate_paths

REPO = Path(__file__).resolve().parent.parent
CORPUS = Path(__file__).parent / "data" / "language"
GOLDEN = CORPUS / "expected.txt"
CASES = sorted(p.name for p in CORPUS.glob("*.yaml"))
GOLDEN_HEADER = [
    "# Expected output of `mapfocus validate CASE`, run inside tests/data/language (the",
    "# Diagnostic.format() lines); regenerate with",
    "# MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_rule_language_corpus.py -k golden",
    "# Cases on which validate crashes hold what was reported before the crash.",
]
# path:line:col: error[code]: message
LINE_RE = re.compile(
    r"^(?P<path>[^:]+\.yaml):(?P<line>\d+):(?P<col>\d+): error\[(?P<code>[a-z0-9-]+)\]: \S"
)


class Main(NamedTuple):
    """The first (main) diagnostic of a case: what the case is about."""

    code: str
    line: int
    col: int
    about: str
    path: str | None = None  # where it is reported, when not in the case itself


# -- library bugs the corpus shows (see the module docstring) --------------------------
CASCADES: dict[str, str] = {}
CRASHES: dict[str, str] = {}
UNREPORTED: dict[str, str] = {}
MAIN_BUGS: dict[str, str] = {}
#: Cases holding several mistakes on purpose.
SEVERAL = ("several-errors-behaviours.yaml", "several-errors-selector.yaml", "with-yes-no.yaml")

# Each case's main mistake: the exact code and position of its first diagnostic.
MAIN: dict[str, Main] = {
    # -- file header -------------------------------------------------------------------
    "behaviours-missing-version.yaml": Main("missing-key", 2, 1, "no 'version'"),
    "behaviours-unknown-kind.yaml": Main("unknown-kind", 3, 7, "'behaviour' for 'behaviours'"),
    "behaviours-unknown-version.yaml": Main("unknown-version", 2, 10, "version: 2"),
    "behaviours-with-selector.yaml": Main("unknown-key", 7, 1, "selector: in a behaviours file"),
    # -- LLBs and action parameters ---------------------------------------------------
    "llb-unknown-primitive.yaml": Main("unknown-primitive", 7, 13, "move_to_neares"),
    "llb-unknown-action-param.yaml": Main("unknown-param", 9, 7, "with: {sped: ...}"),
    "llb-missing-action-param.yaml": Main("missing-param", 7, 11, "move_to_nearest without type"),
    "llb-param-type-speed.yaml": Main("param-type", 8, 14, "speed: fast"),
    "llb-param-type-type-int.yaml": Main("param-type", 7, 18, "type: 3"),
    "llb-unknown-object-type.yaml": Main("unknown-type", 7, 18, "type: itme"),
    "llb-unknown-message.yaml": Main("unknown-message", 9, 16, "message: help_cal"),
    "llb-undeclared-param.yaml": Main("unknown-param", 8, 31, "$sped not declared"),
    "llb-param-wrong-kind.yaml": Main("param-type", 9, 34, "speed: $target (a type)"),
    "param-unknown-kind.yaml": Main("param-kind", 7, 21, "kind: flaot"),
    "llb-without-action.yaml": Main("missing-key", 6, 5, "an LLB without 'action'"),
    "llb-unknown-key.yaml": Main("unknown-key", 7, 5, "'wiht' for 'with'"),
    "llb-required-param-unknown-primitive.yaml": Main(
        "unknown-primitive", 9, 13, "a typo in a parameterised LLB no tree uses"),
    "reserved-name.yaml": Main("reserved-name", 5, 3, "an LLB named 'retry'"),
    "duplicate-behaviour-import.yaml": Main("duplicate-behaviour", 6, 3,
                                            "Wander also in the imported file"),
    "yaml-duplicate-behaviour-key.yaml": Main("yaml-duplicate-key", 10, 3,
                                              "GoToItem twice in one mapping"),
    # -- HLB trees ---------------------------------------------------------------------
    "hlb-unknown-behaviour.yaml": Main("unknown-behaviour", 16, 13, "GoToItm for GoToItem"),
    "hlb-reference-unknown-arg.yaml": Main("unknown-param", 15, 24, "GoToItem: {sped: 0.5}"),
    "hlb-reference-missing-arg.yaml": Main("missing-param", 16, 13,
                                           "GoToObject without its required target"),
    "hlb-cycle.yaml": Main("behaviour-cycle", 21, 13, "SEARCH uses EXPLORE uses SEARCH"),
    "hlb-self-reference.yaml": Main("behaviour-cycle", 14, 13, "PATROL uses PATROL"),
    "hlb-uses-cb.yaml": Main("cb-in-tree", 25, 13, "a CB inside an HLB tree"),
    "hlb-sequence-without-memory.yaml": Main("memory", 14, 9, "sequence without memory"),
    "hlb-selector-without-memory.yaml": Main("memory", 14, 9, "fallback without memory"),
    "hlb-empty-children.yaml": Main("children-count", 10, 19, "children: []"),
    "hlb-children-not-list.yaml": Main("children-count", 16, 11, "children as a mapping"),
    "hlb-decorator-list.yaml": Main("children-count", 13, 9, "inverter: [a, b]"),
    "hlb-retry-without-attempts.yaml": Main("missing-param", 11, 9, "retry without attempts"),
    "hlb-retry-fractional.yaml": Main("param-type", 10, 25, "retry: {attempts: 2.5}"),
    "hlb-timeout-negative.yaml": Main("param-range", 11, 18, "timeout: {seconds: -1}"),
    "hlb-unknown-keyword.yaml": Main("unknown-behaviour", 13, 7, "sequnce: did you mean"),
    "hlb-node-two-keys.yaml": Main("tree-node", 17, 13, "a node mapping with two keys"),
    "hlb-inline-action-unknown.yaml": Main("unknown-primitive", 13, 21, "action: wiat"),
    "hlb-parallel-policy.yaml": Main("enum", 13, 17, "policy: success_on_al"),
    "hlb-unknown-key.yaml": Main("unknown-key", 10, 5, "'tre' for 'tree'"),
    "hlb-condition-not-string.yaml": Main("type", 13, 24, "condition: {a mapping}"),
    # -- conditions (positions are characters inside the string) ------------------------
    "cond-unclosed-paren.yaml": Main("cond-syntax", 13, 78, "an unclosed '('"),
    "cond-chained-comparison.yaml": Main("cond-syntax", 13, 55, "0.1 < distance < 0.3"),
    "cond-incomplete.yaml": Main("cond-syntax", 13, 38, "me.holding =="),
    "cond-unknown-type.yaml": Main("cond-unknown-type", 13, 29, "any puck"),
    "cond-unknown-attribute.yaml": Main("cond-unknown-attribute", 13, 40, "item colour"),
    "cond-unknown-name.yaml": Main("cond-unknown-name", 13, 25, "distance outside where"),
    "cond-unknown-param.yaml": Main("cond-unknown-param", 14, 51, "$reach not declared"),
    "cond-type-error.yaml": Main("cond-type", 13, 44, "'a' < 3"),
    "cond-escaped-quotes.yaml": Main("cond-type", 14, 46, "'a' < 3 after \\\" escapes"),
    "cond-block-scalar.yaml": Main("cond-unknown-type", 15, 19, "itme in a '|' block"),
    # -- CBs ---------------------------------------------------------------------------
    "cb-one-role.yaml": Main("cb-roles", 14, 7, "one role"),
    "cb-role-without-runs.yaml": Main("cb-role-without-behaviour", 15, 7, "role without runs"),
    "cb-without-protocol.yaml": Main("missing-key", 13, 5, "no protocol"),
    "cb-protocol-unknown-role.yaml": Main("unknown-role", 16, 65,
                                          "protocol.roles: supporter: volunter"),
    "cb-protocol-unknown.yaml": Main("unknown-protocol", 15, 21, "protocol.use: recruti"),
    "cb-abort-mate-lost.yaml": Main("cb-abort-mate-lost", 17, 13, "abort.mate_lost is gone"),
    "cb-mate-lost-negative.yaml": Main("range", 15, 95, "protocol.with: mate_lost: -5"),
    "cb-unknown-key.yaml": Main("unknown-key", 18, 5, "'complet' for 'complete'"),
    "cb-complete-syntax.yaml": Main("cond-syntax", 17, 27, "complete: 'a = b'"),
    # -- selector ----------------------------------------------------------------------
    "sel-choose-players-not-a-filter.yaml": Main("choose-players", 12, 22,
                                                 "players: carriers"),
    "sel-choose-players-unknown-attribute.yaml": Main("cond-unknown-attribute", 12, 34,
                                                      "robot_tipe in the players filter"),
    "sel-choose-utility-not-a-number.yaml": Main("choose-utility", 14, 22,
                                                 "utility: held_by (an id)"),
    "sel-choose-utility-unknown-player-field.yaml": Main("cond-unknown-attribute", 14, 41,
                                                         "outer.xx in a utility"),
    "sel-unknown-initial.yaml": Main("unknown-state", 9, 12, "initial: serching"),
    "sel-unreachable-state.yaml": Main("unreachable-state", 21, 5, "nothing leads to it"),
    "sel-dead-end-state.yaml": Main("dead-end-state", 16, 5, "no way out, not final"),
    "sel-unknown-behaviour.yaml": Main("unknown-behaviour", 13, 17, "run: GET-ITEMS"),
    "sel-cb-without-role.yaml": Main("missing-role", 13, 11, "run a CB without role"),
    "sel-unknown-role.yaml": Main("unknown-role", 13, 62, "role: helper"),
    "sel-role-on-non-cb.yaml": Main("role-on-non-cb", 13, 33, "role on an HLB"),
    "sel-unreachable-rule.yaml": Main("unreachable-rule", 14, 11, "a rule after an always-rule"),
    "sel-unknown-condition.yaml": Main("unknown-condition", 13, 18, "when: helpcalled"),
    "sel-when-expression-error.yaml": Main("cond-unknown-attribute", 12, 22, "me.holds"),
    "sel-transition-unknown-state.yaml": Main("unknown-state", 15, 31, "to: carying"),
    "sel-transition-without-when.yaml": Main("missing-key", 15, 11, "{to: carrying}"),
    "sel-named-condition-syntax.yaml": Main("cond-syntax", 6, 26, "'!==' in a named condition"),
    "sel-named-condition-not-string.yaml": Main("type", 7, 13, "far_away: 10"),
    "sel-condition-name-not-identifier.yaml": Main("condition-name", 6, 3, "help-called:"),
    "sel-empty-states.yaml": Main("missing-key", 10, 11, "states: {}"),
    "sel-state-without-rules.yaml": Main("missing-key", 17, 7, "a state without rules"),
    "sel-unknown-state-key.yaml": Main("unknown-key", 14, 7, "'transition' in a state"),
    "sel-unknown-rule-key.yaml": Main("unknown-key", 13, 12, "'if' in a rule"),
    "sel-unknown-transition-key.yaml": Main("unknown-key", 15, 41, "'priority' in a transition"),
    # -- loader ------------------------------------------------------------------------
    "yaml-tab.yaml": Main("yaml-syntax", 6, 1, "a tab in the indentation"),
    "with-yes-no.yaml": Main("yaml-ambiguous-bool", 8, 55, "agree: yes / agree: no"),
    "with-yes-key.yaml": Main("yaml-ambiguous-bool", 8, 7, "yes: as a key of with"),
    "import-missing-behaviours.yaml": Main("import-missing", 4, 46, "a missing behaviours file"),
    "import-cycle-rules.yaml": Main("import-cycle", 4, 11, "rules -> behaviours -> rules",
                                    path="import-cycle-behaviours.yaml"),
    "import-cycle-behaviours.yaml": Main("import-cycle", 4, 11, "behaviours -> rules -> ...",
                                         path="import-cycle-rules.yaml"),
    # -- several at once ---------------------------------------------------------------
    "several-errors-behaviours.yaml": Main("unknown-type", 9, 18, "14 mistakes"),
    "several-errors-selector.yaml": Main("cond-syntax", 7, 45, "9 mistakes"),
}


def _xfail(reasons: dict[str, str], names: list[str]) -> list[object]:
    return [pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=reasons[n]))
            if n in reasons else n for n in names]


def corpus_lines(name: str) -> list[str]:
    """The formatted diagnostics of validating one case, as a user in the folder sees them."""
    with contextlib.chdir(CORPUS):
        report = validate_paths([name])
    assert report.files == [name]
    return [d.format() for d in report.diagnostics]


def _lines_before_crash(name: str) -> list[str]:
    sink = Diagnostics()
    with contextlib.chdir(CORPUS), contextlib.suppress(AssertionError):
        check_rules(name, sink)
    seen: list[str] = []
    for d in sink.sorted():
        if d.format() not in seen:
            seen.append(d.format())
    return seen


def _golden_lines(name: str) -> list[str]:
    """What the golden file holds for ``name``: the lines before the crash, for a crash."""
    return _lines_before_crash(name) if name in CRASHES else corpus_lines(name)


#: Expected lines by case; rewritten first when MAPFOCUS_UPDATE_GOLDEN=1.
golden = golden_file(GOLDEN, GOLDEN_HEADER, CASES, _golden_lines)


def _report(names: list[str]) -> list[Diagnostic]:
    return list(_cached_report(tuple(names)))


@functools.cache
def _cached_report(names: tuple[str, ...]) -> tuple[Diagnostic, ...]:
    with contextlib.chdir(CORPUS):
        return tuple(validate_paths(list(names)).diagnostics)


# -- the corpus itself --------------------------------------------------------------------


def test_corpus_is_large_and_every_case_has_a_main_mistake() -> None:
    assert len(CASES) >= 60
    assert sorted(MAIN) == CASES
    assert set(MAIN_BUGS) | set(CASCADES) | set(SEVERAL) <= set(CASES)


def test_corpus_golden_file_has_no_stale_cases() -> None:
    assert sorted(golden()) == CASES


@pytest.mark.parametrize("name", _xfail({**CRASHES, **UNREPORTED}, CASES))
def test_corpus_case_matches_golden(name: str) -> None:
    lines = corpus_lines(name)
    assert lines == golden()[name]
    assert lines, "an invalid corpus file must be reported"


@pytest.mark.parametrize("name", CASES)
def test_golden_lines_are_well_formed(name: str) -> None:
    for line in golden()[name]:
        m = LINE_RE.match(line)
        assert m is not None, line
        assert int(m["line"]) >= 1 and int(m["col"]) >= 1
        assert "Traceback" not in line


@pytest.mark.parametrize("name", CASES)
def test_golden_lines_name_the_key_path(name: str) -> None:
    for line in golden()[name]:
        if "error[yaml-" not in line:
            assert " (at " in line, line


@pytest.mark.parametrize("name", _xfail(MAIN_BUGS, CASES))
def test_main_mistake_code_and_position(name: str) -> None:
    main_ = MAIN[name]
    first = _report([name])[0]
    assert (first.mark.path, first.code, first.mark.line, first.mark.col) == (
        main_.path or name, main_.code, main_.line, main_.col)


@pytest.mark.parametrize(
    "name", _xfail({**CASCADES, **UNREPORTED}, [n for n in CASES if n not in SEVERAL]))
def test_one_mistake_gives_one_diagnostic(name: str) -> None:
    assert len(_report([name])) == 1


def test_several_mistakes_in_a_behaviour_file_are_all_reported_sorted() -> None:
    got = [(d.code, d.mark.line, d.mark.col) for d in _report(["several-errors-behaviours.yaml"])]
    assert got == [
        ("unknown-type", 9, 18),
        ("unknown-primitive", 11, 13),
        ("unknown-message", 14, 21),
        ("expr-type", 14, 31),  # to: 7 is an expression, a number where an id is wanted
        ("unknown-key", 16, 5),  # 'acton': the missing 'action' is not reported again
        ("memory", 21, 9),
        ("cond-syntax", 29, 58),
        ("param-type", 30, 31),
        ("param-range", 31, 31),
        ("missing-key", 34, 5),  # no protocol:
        ("cb-roles", 35, 7),
        ("param-range", 36, 22),  # abort.timeout: -5
    ]
    assert got == sorted(got, key=lambda t: (t[1], t[2]))


def test_several_mistakes_in_a_selector_are_all_reported_sorted() -> None:
    got = [(d.code, d.mark.line, d.mark.col) for d in _report(["several-errors-selector.yaml"])]
    assert got == [
        ("cond-syntax", 7, 45),
        ("condition-name", 8, 3),
        ("unknown-condition", 14, 18),
        ("unknown-behaviour", 15, 17),
        ("role-on-non-cb", 16, 34),
        ("unknown-state", 18, 31),
        ("missing-key", 19, 11),
        ("unknown-key", 21, 7),
        ("missing-key", 21, 7),
    ]
    assert got == sorted(got, key=lambda t: (t[1], t[2]))


def test_yes_and_no_are_both_reported() -> None:
    got = [(d.code, d.mark.line, d.mark.col) for d in _report(["with-yes-no.yaml"])]
    assert got == [("yaml-ambiguous-bool", 8, 55), ("yaml-ambiguous-bool", 14, 14)]


def test_did_you_mean_hints() -> None:
    hints = {
        "llb-unknown-primitive.yaml": "did you mean 'move_to_nearest'?",
        "hlb-unknown-behaviour.yaml": "did you mean 'GoToItem'?",
        "hlb-unknown-keyword.yaml": "did you mean 'sequence'?",
        "cb-unknown-key.yaml": "did you mean 'complete'?",
        "hlb-inline-action-unknown.yaml": "did you mean 'wait'?",
        "sel-unknown-condition.yaml": "did you mean 'help_called'?",
        "sel-unknown-initial.yaml": "did you mean 'searching'?",
        "llb-unknown-message.yaml": "did you mean 'help_call'?",
        "behaviours-unknown-kind.yaml": "did you mean 'behaviours'?",
    }
    got = {name: _report([name])[0].hint for name in hints}
    assert got == hints


def test_cb_abort_mate_lost_hint_has_balanced_braces() -> None:
    (d,) = _report(["cb-abort-mate-lost.yaml"])
    assert d.hint is not None and "'protocol: {with: {mate_lost: SECONDS}}'" in d.hint


def test_a_broken_named_condition_is_recorded_once() -> None:
    sink = Diagnostics()
    with contextlib.chdir(CORPUS):
        check_rules("sel-named-condition-syntax.yaml", sink)
    assert [d.code for d in sink.items] == ["cond-syntax"]


# -- mapfocus validate, in process -----------------------------------------------------


@pytest.mark.parametrize("name", _xfail({**CRASHES, **UNREPORTED}, CASES))
def test_cli_exits_1_on_each_corpus_file(
    name: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(CORPUS)
    assert main(["validate", name]) == 1
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.splitlines()
    assert lines[:-1] == golden()[name]
    assert re.fullmatch(r"\d+ errors? in 1 file", lines[-1])
    assert "Traceback" not in err


def test_cli_shipped_rules_and_behaviours_are_valid(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(REPO)
    assert main(["validate", "rules/", "behaviours/"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert re.fullmatch(r"\d+ files valid\n", out)


def _diagnostic_lines(doc: dict[str, object]) -> set[str]:
    rows = doc["diagnostics"]
    assert isinstance(rows, list)
    return {
        Diagnostic(Mark(os.path.normpath(r["path"]), r["line"], r["col"]), r["code"],
                   r["message"], r["severity"], r["key_path"], r["hint"]).format()
        for r in rows
    }


def test_cli_json_returns_every_files_errors(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    names = [n for n in CASES if n not in CRASHES]
    monkeypatch.chdir(CORPUS)
    assert main(["validate", "--format", "json", *names]) == 1
    out, err = capsys.readouterr()
    assert err == ""
    doc = json.loads(out)
    assert doc["ok"] is False and doc["files"] == names and doc["dropped"] == 0
    assert doc["errors"] == len(doc["diagnostics"])
    assert _diagnostic_lines(doc) == {line for n in names for line in golden()[n]}


def test_cli_json_on_the_corpus_folder_returns_every_files_errors(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(CORPUS)
    assert main(["validate", "--format", "json", "."]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert sorted(os.path.normpath(f) for f in doc["files"]) == CASES
    assert _diagnostic_lines(doc) == {line for n in CASES for line in golden()[n]}


# -- the real process -------------------------------------------------------------------


#: A handful of cases checked in a real process, all in one run.
PROCESS_CASES = [
    "cond-unclosed-paren.yaml", "import-cycle-rules.yaml", "llb-unknown-primitive.yaml",
    "sel-unknown-condition.yaml", "several-errors-behaviours.yaml",
    "several-errors-selector.yaml", "with-yes-no.yaml", "yaml-tab.yaml",
]


@pytest.mark.slow
def test_process_exits_1_without_traceback_and_prints_every_files_errors() -> None:
    proc = run_cli("validate", *PROCESS_CASES, cwd=CORPUS)
    assert "Traceback" not in proc.stderr + proc.stdout
    assert (proc.returncode, proc.stdout) == (1, "")
    *lines, summary = proc.stderr.splitlines()
    expected = {line for n in PROCESS_CASES for line in golden()[n]}
    assert set(lines) == expected and len(lines) == len(expected)
    paths = [line.split(":", 1)[0] for line in lines]
    assert paths == sorted(paths)
    assert summary == f"{len(expected)} errors in {len(PROCESS_CASES)} files"


@pytest.mark.slow
def test_process_reports_a_crashing_case_as_diagnostics() -> None:
    proc = run_cli("validate", "hlb-unknown-key.yaml", cwd=CORPUS)
    assert "Traceback" not in proc.stderr + proc.stdout
    assert (proc.returncode, proc.stdout) == (1, "")
    assert proc.stderr.splitlines()[:-1] == golden()["hlb-unknown-key.yaml"]
