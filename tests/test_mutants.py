"""Mutants of the shipped files: validation never crashes, and what validates runs.

Hypothesis mutates one of the shipped files the foraging scenario reads
(``scenarios/foraging.yaml``, ``rules/*.yaml``, ``behaviours/*.yaml``) in a
copy of the tree: a scalar becomes another type or an extreme, a key is
deleted, duplicated or renamed, or a line of junk is inserted. Then

* ``mapfocus validate`` on the scenario (in this process) exits 0 or 1, never
  3, and prints no traceback: every problem is a located diagnostic;
* a mutant that validates runs: ``run_scenario`` for 1.5 simulated seconds
  with 2 robots raises nothing and does not hang (a ``signal.alarm`` guard).

Derandomized and bounded (a dozen examples), so CI sees the same mutants
every time and the test takes seconds.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pytest
from helpers import alarm
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from mapfocus.cli import main
from mapfocus.lang.scenario import load_scenario
from mapfocus.sim.run import run_scenario

ROOT = Path(__file__).parent.parent
SOURCES = ["scenarios/foraging.yaml",
           *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "rules").glob("*.yaml")),
           *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "behaviours").glob("*.yaml"))]
TEXTS = {name: (ROOT / name).read_text(encoding="utf-8") for name in SOURCES}

#: What a scalar may become: other types and extremes.
VALUES = ["-1", "0", "-0.0", "1e300", "-1e300", "1e-300", ".inf", "-.inf", ".nan", "''", "[]",
          "{}", "~", "yes", "true", "'text'", "1_000", "0x10", "017", "1:30", "\U0001f4a5",
          "[1, [2, [3]]]", "{a: {b: {c: 1}}}", "99999999999999999999", "&x 1", "*nowhere",
          "!!python/none ''", "\"\\u0000\""]
JUNK = ["junk: [", "\t- ?", "&a *a", "<<: {}", "? [a]\n: b", "%YAML 1.1", "---", "}{", "'",
        "key: value: other", "- - -"]
KEY_VALUE = re.compile(r"^(\s*-?\s*)([A-Za-z_][\w-]*)(:\s+)([^#\n{}\[\],]+?)(\s*(#.*)?)$")


@dataclass(frozen=True)
class Mutation:
    """``kind`` applied to line ``line`` (modulo the file's) of ``file``."""

    file: str
    kind: str
    line: int
    value: str

    def apply(self, text: str) -> str:
        lines = text.split("\n")
        if self.kind == "scalar":  # the line-th plain "key: value" line
            spots = [i for i, s in enumerate(lines) if KEY_VALUE.match(s)]
            if spots:
                i = spots[self.line % len(spots)]
                lines[i] = KEY_VALUE.sub(lambda m: f"{m[1]}{m[2]}{m[3]}{self.value}{m[5]}",
                                         lines[i])
            return "\n".join(lines)
        i = self.line % max(len(lines), 1)
        if self.kind == "delete":
            del lines[i]
        elif self.kind == "duplicate":
            lines.insert(i, lines[i])
        elif self.kind == "rename":
            lines[i] = re.sub(r"([A-Za-z_][\w-]*):", lambda m: m[1][::-1] + "x:", lines[i],
                              count=1)
        else:  # junk
            lines.insert(i, self.value)
        return "\n".join(lines)


MUTATIONS = st.builds(
    Mutation, st.sampled_from(SOURCES),
    st.sampled_from(["scalar", "scalar", "delete", "duplicate", "rename", "junk"]),
    st.integers(0, 400), st.sampled_from(VALUES + JUNK))




@pytest.fixture(scope="module")
def tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the files the scenario reads, each test example rewriting one."""
    root = tmp_path_factory.mktemp("mutants")
    for name, text in TEXTS.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text, encoding="utf-8")
    return root


@given(mutation=MUTATIONS)
@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_a_mutant_validates_or_is_refused_and_what_validates_runs(
        mutation: Mutation, tree: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for name, text in TEXTS.items():  # undo the previous example's mutant
        (tree / name).write_text(text, encoding="utf-8")
    mutant = tree / mutation.file
    mutant.write_text(mutation.apply(TEXTS[mutation.file]), encoding="utf-8")
    scenario = tree / "scenarios" / "foraging.yaml"
    with alarm(60):
        code = main(["validate", str(scenario)])
    err = capsys.readouterr().err
    assert code in (0, 1), f"{mutation}: validate exited {code}: {err}"
    assert "Traceback" not in err and "internal error" not in err, f"{mutation}: {err}"
    event(f"validate exits {code}")
    if code != 0:
        return
    sc = load_scenario(scenario)
    if sc.team.members is None:
        sc = sc.with_overrides(robots=2)
    with alarm(60):
        result = run_scenario(sc, time_limit=1.5)
    assert result is not None


def test_the_mutations_change_the_files() -> None:
    """Each kind of mutation does something to a shipped file."""
    text = TEXTS["scenarios/foraging.yaml"]
    for kind, value in [("scalar", ".nan"), ("delete", ""), ("duplicate", ""), ("rename", ""),
                        ("junk", "junk: [")]:
        assert Mutation("scenarios/foraging.yaml", kind, 20, value).apply(text) != text, kind
    mutated = Mutation("scenarios/foraging.yaml", "scalar", 0, "1e300").apply(text)
    assert "version: 1e300" in mutated
