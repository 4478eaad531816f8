"""One exception hierarchy: every public exception of the package is a MapFocusError.

A caller that writes ``except MapFocusError`` must catch every error the
library raises on purpose, and ``mapfocus`` (the command) relies on it to
tell a user's mistake (exit 1 or 2, one line) from a bug (exit 3, "internal
error"). The walk below imports every module of the package, so that a new
module with its own exception class is checked without being listed here.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import subprocess
import sys
import types
from pathlib import Path

import pytest

import mapfocus
from mapfocus.cli import main
from mapfocus.errors import MapFocusError

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "foraging.yaml"


def _module_names() -> list[str]:
    """Every module of the package, by name (walking imports the packages only)."""
    return sorted(m.name for m in pkgutil.walk_packages(mapfocus.__path__, "mapfocus."))


def offenders(module: types.ModuleType) -> list[str]:
    """Public exception classes defined in ``module`` outside the hierarchy.

    Public: the name does not start with ``_``. Defined in the module: a class
    it merely imports is checked where it is defined.
    """
    return sorted(
        f"{module.__name__}.{name}" for name, obj in vars(module).items()
        if inspect.isclass(obj) and issubclass(obj, BaseException)
        and obj.__module__ == module.__name__ and not name.startswith("_")
        and not issubclass(obj, MapFocusError)
    )


def _import(name: str) -> types.ModuleType:
    """Import ``name``; skip (saying which) when an optional third-party package is missing."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        missing = exc.name or ""
        if missing == "mapfocus" or missing.startswith("mapfocus."):
            raise  # a module of ours that is missing is a bug, not an optional extra
        pytest.skip(f"{name} needs the optional package {missing!r}, which is not installed")


MODULES = _module_names()


def test_the_walk_finds_every_layer() -> None:
    # Guards the test below: a walk that found nothing would check nothing.
    layers = {"model", "focus", "runtime", "lang", "bt", "robot", "sim", "viz",
              "experiments", "bench"}
    assert {n.split(".")[1] for n in MODULES} >= layers | {"cli", "errors", "diagnostics"}
    assert len(MODULES) >= 45


@pytest.mark.parametrize("name", MODULES)
def test_public_exceptions_derive_from_mapfocus_error(name: str) -> None:
    bad = offenders(_import(name))
    assert not bad, f"not derived from mapfocus.errors.MapFocusError: {', '.join(bad)}"


def test_offenders_names_public_classes_defined_in_the_module_only() -> None:
    module = types.ModuleType("fake")
    exec(
        "from mapfocus.errors import MapFocusError\n"
        "class Good(MapFocusError, ValueError): pass\n"
        "class Bad(ValueError): pass\n"
        "class AlsoBad(BaseException): pass\n"
        "class _Private(Exception): pass\n"
        "class NotAnError: pass\n"
        "from json import JSONDecodeError\n",  # imported, not defined here
        module.__dict__,
    )
    assert offenders(module) == ["fake.AlsoBad", "fake.Bad"]


# -- the command: a user's mistake is not an internal error --------------------------


@pytest.mark.slow
def test_too_many_robots_is_a_one_line_usage_error() -> None:
    """``--robots 3000`` cannot be laid out in the 10 x 10 m arena: the
    command says so in one line and exits 2, as for other bad option values."""
    proc = subprocess.run(
        [sys.executable, "-m", "mapfocus.cli", "run", str(SCENARIO), "--robots", "3000",
         "--quiet"], capture_output=True, text=True, timeout=120, check=False, cwd=ROOT)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("mapfocus run: error: ")
    assert "cannot place 3000 robots" in lines[0]
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    assert proc.stdout == ""


def test_a_scenario_file_whose_team_does_not_fit_is_invalid_input(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The same mistake written in the file itself is invalid input: exit 1,
    one line, through the handler of every MapFocusError."""
    text = SCENARIO.read_text(encoding="utf-8")
    text = text.replace("../rules/foraging.yaml", str(ROOT / "rules" / "foraging.yaml"))
    text = text.replace("size: [10, 10]", "size: [4, 4]").replace("count: 10", "count: 2")
    text = text.replace("size: 4\n", "size: 200\n")
    crowded = tmp_path / "crowded.yaml"
    crowded.write_text(text, encoding="utf-8")
    assert main(["run", str(crowded), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.splitlines() == [f"mapfocus: error: {crowded}: cannot place 200 robots "
                                "in the arena"]
