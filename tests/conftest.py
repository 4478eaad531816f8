"""Shared fixtures: py_trees keeps blackboard storage process-global, so each
test starts with a clean one."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, Iterator

import pytest
from hypothesis import HealthCheck, settings

# CI draws the same examples every run (derandomize), so that a red run can be
# replayed and a green one is not luck; HYPOTHESIS_PROFILE=explore draws new,
# and more, examples when hunting for bugs.
settings.register_profile(
    "ci", max_examples=60, deadline=None, derandomize=True,
    suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "explore", max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(autouse=True)
def _clean_blackboard() -> Iterator[None]:
    import py_trees

    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


# -- long runs started early ---------------------------------------------------------------
# A few slow tests run whole missions in a subprocess (what their issues' acceptance asks
# for). The suite itself uses one core; started as soon as the tests are collected, these
# runs use the second one meanwhile, and their tests only collect the results.
_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_UNIMPORTABLE = """
import sys
sys.modules["mapfocus.testing.handshake"] = None  # importing it now raises ImportError
from mapfocus.cli import main
code = main(["run", "scenarios/foraging.yaml", "--robots", "4", "--seed", "1", "--json"])
assert "mapfocus.testing.handshake" not in [m for m in sys.modules if sys.modules[m]]
sys.exit(code)
"""
#: name -> (the test that reads it, the command)
EARLY_RUNS: dict[str, tuple[str, list[str]]] = {
    "foraging-without-reference": (
        "tests/test_protocols.py::test_foraging_runs_to_the_same_trace_without_the_reference",
        ["-c", _UNIMPORTABLE]),
    **{f"sectors-{seed}": (
        "tests/test_sectors.py::test_sector_coverage_completes_without_refused_moves",
        ["-m", "mapfocus.cli", "run", "scenarios/sectors.yaml", "--seed", str(seed), "--json"])
       for seed in (1, 3)},
}
_started: dict[str, subprocess.Popen[str]] = {}


def _start(name: str) -> subprocess.Popen[str]:
    if name not in _started:
        _started[name] = subprocess.Popen(
            [sys.executable, *EARLY_RUNS[name][1]], cwd=_ROOT, text=True,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            env={**os.environ, "PYTHONHASHSEED": "0"})
    return _started[name]


def pytest_collection_finish(session: pytest.Session) -> None:
    selected = {item.nodeid.split("[")[0] for item in session.items}
    for name, (test, _argv) in EARLY_RUNS.items():
        if test in selected:
            _start(name)


@pytest.fixture(scope="session")
def early_run() -> Callable[[str], tuple[int, str, str]]:
    """The result of a long run started early: (exit status, stdout, stderr)."""
    done: dict[str, tuple[int, str, str]] = {}

    def result(name: str) -> tuple[int, str, str]:
        if name not in done:
            proc = _start(name)
            out, err = proc.communicate(timeout=900)
            done[name] = (proc.returncode, out, err)
        return done[name]

    return result


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """Runs whose test never came (a stopped or filtered session) end with it."""
    for proc in _started.values():
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
