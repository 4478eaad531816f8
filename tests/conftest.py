"""Shared fixtures: py_trees keeps blackboard storage process-global, so each
test starts with a clean one."""

from __future__ import annotations

import os
from collections.abc import Iterator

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
