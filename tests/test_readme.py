"""The README's library example runs and prints what it says."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_library_example_prints_the_focused_map() -> None:
    example = _python_blocks()[0]
    assert len(example.strip().splitlines()) <= 15
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(example, "README.md", "exec"), {})
    lines = sorted(out.getvalue().splitlines())
    assert lines == ["help-1 EVERYWHERE", "puck-1 Point(1, 0.5, 0)"]


def test_registering_a_metric_example_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    import mapfocus.focus.metrics as metrics

    # register_metric adds to the module's DEFAULT_REGISTRY: let it add to a
    # copy, and leave the process-wide registry as it was.
    fresh = metrics.DEFAULT_REGISTRY.copy()
    monkeypatch.setattr(metrics, "DEFAULT_REGISTRY", fresh)
    exec(compile(_python_blocks()[1], "README.md", "exec"), {})
    assert "heavier_than" in fresh.names()


def test_readme_starts_with_the_two_commands() -> None:
    first_block = re.search(r"```sh\n(.*?)```", README.read_text(), flags=re.S)
    assert first_block is not None
    lines = [ln for ln in first_block.group(1).splitlines() if ln.strip()]
    assert len(lines) == 2
    assert "mapfocus run scenarios/foraging.yaml" in lines[0] and "pytest" in lines[1]
    ci = (README.parent / ".ci" / "run").read_text()
    assert lines[1].split("#")[0].strip() in ci
