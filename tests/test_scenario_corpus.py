"""Scenario files under ``mapfocus validate``: an invalid corpus, its golden output, the CLI.

The corpus (``tests/data/scenarios``) holds small, realistic scenario files
with one main mistake each (``several-errors.yaml`` holds many on purpose);
``valid-*.yaml`` are valid. They run the shipped ``rules/foraging.yaml``
(``../../../rules/foraging.yaml``), except ``rules-invalid.yaml``, which names
a broken file of the rule-file corpus. ``expected.txt`` is the exact output of
validating each case from inside the corpus folder; regenerate it with::

    MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_scenario_corpus.py -k corpus

and review the diff by eye.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
from pathlib import Path

import pytest
from helpers import golden_file, run_cli

from mapfocus.cli import main
from mapfocus.diagnostics import Diagnostics
from mapfocus.errors import ConfigError
from mapfocus.lang.scenario import check_scenario, load_scenario
from mapfocus.lang.validate import validate_paths

REPO = Path(__file__).resolve().parent.parent
CORPUS = Path(__file__).parent / "data" / "scenarios"
GOLDEN = CORPUS / "expected.txt"
STORED = sorted(p.name for p in CORPUS.glob("*.yaml"))
VALID = [n for n in STORED if n.startswith("valid-")]
INVALID_STORED = [n for n in STORED if n not in VALID]
GOLDEN_HEADER = [
    "# Expected output of `mapfocus validate CASE`, run inside tests/data/scenarios (the",
    "# Diagnostic.format() lines); regenerate with",
    "# MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_scenario_corpus.py -k corpus",
    "# valid-*.yaml have no lines.",
]
# path:line:col: error[code]: message
LINE_RE = re.compile(
    r"^(?P<path>[^:]+\.yaml):(?P<line>\d+):(?P<col>\d+): error\[(?P<code>[a-z-]+)\]: \S"
)


def corpus_lines(name: str) -> list[str]:
    """The formatted diagnostics of validating one case, as a user in the folder sees them."""
    with contextlib.chdir(CORPUS):
        report = validate_paths([name])
    assert report.files == [name]
    return [d.format() for d in report.diagnostics]


#: Expected lines by case; rewritten first when MAPFOCUS_UPDATE_GOLDEN=1.
golden = golden_file(GOLDEN, GOLDEN_HEADER, STORED, corpus_lines)


# -- the corpus and its golden output -------------------------------------------


def test_corpus_is_large_enough() -> None:
    assert len(INVALID_STORED) >= 25
    assert len(VALID) >= 3


@pytest.mark.parametrize("name", STORED)
def test_corpus_case_matches_golden(name: str) -> None:
    lines = corpus_lines(name)
    assert lines == golden()[name]
    if name in VALID:
        assert lines == []
    else:
        assert lines, "an invalid corpus file must be reported"
        for line in lines:
            m = LINE_RE.match(line)
            assert m is not None, line
            assert int(m["line"]) >= 1 and int(m["col"]) >= 1
            assert "Traceback" not in line


def test_corpus_golden_file_has_no_stale_cases() -> None:
    assert sorted(golden()) == STORED


def test_golden_lines_name_the_key_path() -> None:
    for name, lines in golden().items():
        for line in lines:
            if "error[yaml-" in line or "error[type]: a mapfocus file" in line:
                continue
            assert " (at " in line, f"{name}: {line}"


# The single main mistake of each case: its code, position and hint (None: not checked).
MAIN_MISTAKE: dict[str, tuple[str, int, int, str | None]] = {
    "arena-size-negative.yaml": ("range", 10, 13, None),
    "background-kind-declared.yaml": ("traffic-kind", 42, 9,
                                      "use a kind no rule file declares, e.g. 'chatter'"),
    "background-rate-negative.yaml": ("traffic-rate", 41, 9, None),
    "dynamic-rate-too-large.yaml": ("dynamic-rate", 42, 16, None),
    "params-out-of-range.yaml": ("param-type", 41, 18, None),
    "params-unknown.yaml": ("unknown-param", 41, 17, "did you mean 'help_call_age'?"),
    "radio-retention-zero.yaml": ("radio-retention", 27, 14, None),
    "arena-size-one-number.yaml": ("length", 10, 9, None),
    "camera-forget-unknown-type.yaml": ("unknown-type", 36, 74, "did you mean 'item'?"),
    "camera-fov-too-wide.yaml": ("range", 36, 21, None),
    "camera-fov-zero.yaml": ("range", 36, 21, None),
    "camera-none-goes-home.yaml": ("missing-capability", 36, 15, None),
    "compute-cost-negative.yaml": ("compute-cost", 40, 36, None),
    "compute-cost-unknown-kind.yaml": ("unknown-key", 40, 28, "did you mean 'object'?"),
    "compute-rate-zero.yaml": ("compute-rate", 40, 17, None),
    "dt-too-large.yaml": ("range", 8, 5, None),
    "duplicate-key.yaml": ("yaml-duplicate-key", 16, 3, None),
    "duplicate-robot-id.yaml": ("duplicate-robot-id", 41, 12, None),
    "focus-enabled-yes.yaml": ("yaml-ambiguous-bool", 20, 12, None),
    "focus-strength-out-of-range.yaml": ("range", 21, 13, None),
    "gripper-none-catches.yaml": ("missing-capability", 34, 16,
                                  "give 'forager' a gripper, or let it run rules whose "
                                  "behaviours need no gripper"),
    "gripper-not-a-mapping.yaml": ("type", 34, 16, None),
    "heading-string.yaml": ("type", 39, 44, None),
    "home-corner-typo.yaml": ("enum", 11, 18, None),
    "home-too-large.yaml": ("home-too-large", 11, 28, None),
    "item-in-home.yaml": ("item-in-home", 13, 27, None),
    "item-outside-arena.yaml": ("outside-arena", 13, 27, None),
    "item-position-three-numbers.yaml": ("length", 13, 15, None),
    "items-count-mismatch.yaml": ("items-count", 13, 10, None),
    "items-do-not-fit.yaml": ("items-do-not-fit", 13, 10, None),
    "items-margin-too-large.yaml": ("items-do-not-fit", 16, 11, None),
    "kind-typo.yaml": ("unknown-kind", 3, 7, "did you mean 'scenario'?"),
    "max-speed-string.yaml": ("type", 31, 16, None),
    "member-missing-type.yaml": ("missing-key", 39, 7, None),
    "missing-name.yaml": ("missing-key", 2, 1, None),
    "missing-robot-types.yaml": ("missing-key", 2, 1, None),
    "missing-rules.yaml": ("missing-key", 2, 1, None),
    "missing-version.yaml": ("missing-key", 2, 1, "add 'version: 1'"),
    "no-robot-types.yaml": ("no-robot-types", 27, 14, None),
    "not-a-mapping.yaml": ("type", 2, 1, None),
    "radio-bandwidth-string.yaml": ("type", 26, 14, None),
    "radio-loss-out-of-range.yaml": ("range", 25, 9, None),
    "radio-range-zero.yaml": ("range", 23, 10, None),
    "range-count-zero.yaml": ("range", 35, 22, None),
    "robot-id-pattern.yaml": ("pattern", 39, 12, None),
    "robot-outside-arena.yaml": ("outside-arena", 39, 45, None),
    "robot-radius-negative.yaml": ("range", 29, 13, None),
    "robot-type-name-space.yaml": ("pattern", 28, 3, None),
    "robot-type-rules-missing.yaml": ("rules-missing", 32, 12, None),
    "robots-overlap.yaml": ("robots-overlap", 40, 43, None),
    "rules-kind.yaml": ("rules-kind", 5, 8, None),
    "rules-missing.yaml": ("rules-missing", 5, 8, None),
    "seed-float.yaml": ("type", 6, 7, None),
    "seed-negative.yaml": ("range", 6, 7, None),
    "support-radius-zero.yaml": ("range", 18, 19, None),
    "team-both-forms.yaml": ("team-form", 38, 3, None),
    "team-size-zero.yaml": ("range", 38, 9, None),
    "team-unknown-key.yaml": ("unknown-key", 39, 3, "did you mean 'mix'?"),
    "time-limit-zero.yaml": ("range", 7, 13, None),
    "unknown-robot-type-member.yaml": ("unknown-robot-type", 40, 24, "declared: forager"),
    "unknown-robot-type-mix.yaml": ("unknown-robot-type", 39, 18, "did you mean 'forager'?"),
    "unknown-sensor-key.yaml": ("unknown-key", 33, 26, "did you mean 'noise'?"),
    "unknown-sensor.yaml": ("unknown-key", 36, 7, "did you mean 'camera'?"),
    "unknown-top-key.yaml": ("unknown-key", 7, 1, "did you mean 'time_limit'?"),
    "unknown-version.yaml": ("unknown-version", 2, 10, "this release reads 1"),
}


def test_every_single_mistake_case_is_documented() -> None:
    several = {"several-errors.yaml", "reserved-robot-id.yaml", "rules-invalid.yaml"}
    assert set(MAIN_MISTAKE) | several == set(INVALID_STORED)


@pytest.mark.parametrize("name", sorted(MAIN_MISTAKE))
def test_main_mistake_code_and_position(name: str) -> None:
    code, line, col, hint = MAIN_MISTAKE[name]
    with contextlib.chdir(CORPUS):
        report = validate_paths([name])
    assert [(d.mark.path, d.code, d.mark.line, d.mark.col) for d in report.diagnostics] == [
        (name, code, line, col)
    ]
    if hint is not None:
        assert report.diagnostics[0].hint == hint


def test_errors_of_the_named_rule_file_are_reported_in_that_file() -> None:
    with contextlib.chdir(CORPUS):
        report = validate_paths(["rules-invalid.yaml", "../rules/unknown-metric.yaml"])
    # Reported once although both reach it, at the rule file's own position.
    assert [(d.mark.path, d.code, d.mark.line, d.mark.col) for d in report.diagnostics] == [
        ("../rules/unknown-metric.yaml", "unknown-metric", 7, 7)
    ]


def test_reserved_ids_home_and_items() -> None:
    with contextlib.chdir(CORPUS):
        report = validate_paths(["reserved-robot-id.yaml"])
    assert [(d.code, d.key_path) for d in report.diagnostics] == [
        ("reserved-robot-id", "team.members[0].id"), ("reserved-robot-id", "team.members[1].id")
    ]


def test_several_errors_all_reported_sorted_by_line() -> None:
    with contextlib.chdir(CORPUS):
        report = validate_paths(["several-errors.yaml"])
    got = [(d.code, d.mark.line) for d in report.diagnostics]
    assert [code for code, _ in got] == [
        "range", "unknown-key", "range", "enum", "items-count", "outside-arena", "range",
        "unknown-key", "unknown-type", "unknown-robot-type",
    ]
    assert got == sorted(got, key=lambda t: t[1])


def test_load_scenario_raises_with_every_diagnostic() -> None:
    with contextlib.chdir(CORPUS), pytest.raises(ConfigError) as caught:
        load_scenario("several-errors.yaml")
    assert len(caught.value.diagnostics) == len(golden()["several-errors.yaml"])
    assert str(caught.value).splitlines() == golden()["several-errors.yaml"]


def test_load_scenario_refuses_a_rule_file() -> None:
    sink = Diagnostics()
    assert check_scenario(REPO / "rules" / "foraging.yaml", sink) is None
    assert [(d.code, d.hint) for d in sink.items] == [
        ("wrong-kind", "load rule and behaviour files with mapfocus.lang.rules.load_rules")
    ]


@pytest.mark.parametrize("name", VALID)
def test_valid_cases_load(name: str) -> None:
    with contextlib.chdir(CORPUS):
        scenario = load_scenario(name)
    assert scenario.rules == str(REPO / "rules" / "foraging.yaml")
    assert scenario.robots()


# -- mapfocus validate, in process ----------------------------------------------


@pytest.mark.parametrize("name", INVALID_STORED)
def test_cli_exits_1_on_each_invalid_corpus_file(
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


@pytest.mark.parametrize("name", VALID)
def test_cli_exits_0_on_valid_corpus_files(
    name: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(CORPUS)
    assert main(["validate", name]) == 0
    assert capsys.readouterr() == ("1 file valid\n", "")


def test_cli_shipped_scenarios_are_valid(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(REPO)
    shipped = len(list((REPO / "scenarios").rglob("*.yaml")))
    assert main(["validate", "scenarios/"]) == 0
    assert capsys.readouterr().out == f"{shipped} file{'s' if shipped > 1 else ''} valid\n"


def test_cli_json_format(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(CORPUS)
    argv = ["validate", "--format", "json", "several-errors.yaml", "valid-small.yaml"]
    assert main(argv) == 1
    out, err = capsys.readouterr()
    assert err == ""
    doc = json.loads(out)
    assert doc["ok"] is False
    assert doc["files"] == ["several-errors.yaml", "valid-small.yaml"]
    assert doc["errors"] == len(golden()["several-errors.yaml"]) and doc["dropped"] == 0
    first = doc["diagnostics"][0]
    assert (first["path"], first["line"], first["col"], first["code"], first["key_path"]) == (
        "several-errors.yaml", 6, 7, "range", "seed")


def test_validate_whole_corpus_folder_reports_every_invalid_file() -> None:
    with contextlib.chdir(CORPUS):
        report = validate_paths(["."])
    paths = {os.path.normpath(d.mark.path) for d in report.diagnostics}
    expected = {line.split(":", 1)[0] for name in INVALID_STORED for line in golden()[name]}
    assert paths == expected
    assert not any(os.path.basename(p).startswith("valid-") for p in paths)
    assert len(report.files) == len(STORED)


# -- the real process --------------------------------------------------------------


@pytest.mark.slow
def test_process_exit_0_on_shipped_scenarios() -> None:
    proc = run_cli("validate", "scenarios/", cwd=REPO, timeout=120)
    assert (proc.returncode, proc.stderr) == (0, "")
    assert proc.stdout.endswith("valid\n")


@pytest.mark.slow
def test_process_exit_1_on_whole_corpus() -> None:
    proc = run_cli("validate", str(CORPUS), cwd=REPO, timeout=120)
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr + proc.stdout
    lines = proc.stderr.splitlines()
    assert lines[-1].endswith(f"in {len(STORED)} files")
    for line in lines[:-1]:
        assert LINE_RE.match(line), line
    codes = {LINE_RE.match(line)["code"] for line in lines[:-1]}  # type: ignore[index]
    assert {"outside-arena", "unknown-robot-type", "rules-missing", "items-do-not-fit",
            "duplicate-robot-id", "team-form", "unknown-metric"} <= codes


@pytest.mark.slow
def test_process_exit_2_on_missing_scenario(tmp_path: Path) -> None:
    proc = run_cli("validate", "nope.yaml", cwd=tmp_path, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
