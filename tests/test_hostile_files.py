"""The hostile-files table (issue 13): no file a user can write ends in an
internal error, a traceback or a hang, and every file that validates runs.

``tests/data/hostile/`` holds the table (written by ``tools/hostile_files.py``,
which says what each group of cases is): every file case named in issue 13
and some two hundred more. One more case is made here rather than stored,
being over the loader's size limit (1 MiB); the node limit (100k) is reached
by aliases (``raw-node-limit-aliases.yaml``), since 100k scalars take seconds
to parse.

Each file goes through ``mapfocus validate`` in this process, under a 60 s
alarm: exit 0 or 1, never 3, no traceback; its output is compared with the
golden file ``tests/data/hostile/expected.txt`` (regenerate with
``MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_hostile_files.py -k
golden`` and review the diff: that file is where the table's messages are
read). A scenario that validates then runs for 10 simulated seconds and must
exit 0.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from helpers import alarm, golden_file

from mapfocus.cli import main

FOLDER = Path(__file__).parent / "data" / "hostile"
ROOT = Path(__file__).parent.parent
ALARM_S = 60

#: Cases made by the test (too large to store): name -> contents.
GENERATED: dict[str, str] = {
    "gen-too-large.yaml": "version: 1\nkind: rules\n" + "# padding\n" * 110_000,
}
STORED = sorted(p.name for p in FOLDER.glob("*.yaml"))
CASES = STORED + sorted(GENERATED)




@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("hostile")
    for name, text in GENERATED.items():
        (folder / name).write_text(text, encoding="utf-8")
    return folder


def path_of(case: str, generated: Path) -> Path:
    return (generated if case in GENERATED else FOLDER) / case


def shown(text: str, folder: Path) -> list[str]:
    """Output lines with the table's folder (and the repository) left out."""
    for prefix, short in ((f"{folder}/", ""), (f"{FOLDER}/", ""), (f"{ROOT}/", "<root>/")):
        text = text.replace(prefix, short)
    return text.splitlines()


def validate(case: str, generated: Path,
             capsys: pytest.CaptureFixture[str]) -> tuple[int, list[str]]:
    """``mapfocus validate CASE``: its exit status and output, checked for
    what must never happen."""
    path = path_of(case, generated)
    with alarm(ALARM_S):
        code = main(["validate", str(path)])
    out, err = capsys.readouterr()
    assert code in (0, 1), f"{case}: validate exited {code}: {err}"
    assert "Traceback" not in err and "internal error" not in err, err
    return code, shown(out + err, path.parent)


def golden_lines(case: str) -> list[str]:
    """For regenerating: validate ``case`` again, outside pytest's capture."""
    import contextlib
    import io
    import tempfile

    out = io.StringIO()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name, text in GENERATED.items():
            (folder / name).write_text(text, encoding="utf-8")
        path = path_of(case, folder)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            main(["validate", str(path)])
        return shown(out.getvalue(), path.parent)


HEADER = [
    "# What 'mapfocus validate FILE' prints for each file of tests/data/hostile",
    "# (and the cases tests/test_hostile_files.py makes), paths relative to that",
    "# folder; regenerate with",
    "# MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_hostile_files.py -k golden",
]
golden = golden_file(FOLDER / "expected.txt", HEADER, CASES, golden_lines)


@pytest.mark.parametrize("case", CASES)
def test_hostile_file(case: str, generated: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, lines = validate(case, generated, capsys)
    assert lines == golden()[case], f"{case}: validate's output is not the golden one"
    if code == 0 and case.startswith("sc-"):
        path = path_of(case, generated)
        with alarm(ALARM_S):
            run = main(["run", str(path), "--time-limit", "10", "--quiet", "--json"])
        out, err = capsys.readouterr()
        assert run == 0, f"{case} validated but run exited {run}: {err}"
        assert json.loads(out)["sim_time_s"] <= 10.0, out  # less: the mission completed


def test_the_golden_file_has_every_case_and_no_other() -> None:
    assert sorted(golden()) == sorted(CASES)


def test_the_table_is_large_enough() -> None:
    """Every file case of issue 13, and at least 100 more."""
    issue = [c for c in CASES if "-issue-" in c]
    assert len(issue) >= 20
    assert len(CASES) - len(issue) >= 100
    # Every kind of file is there, and files that validate and run.
    assert {c.split("-")[0] for c in CASES} >= {"raw", "sc", "ru", "be", "gen"}
    assert sum(not golden()[c][:-1] and c.startswith("sc-") for c in CASES) >= 10
