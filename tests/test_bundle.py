"""Scenario bundles: every file a run needs, as data that materializes anywhere."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from mapfocus.experiments.bundle import Bundle, BundleError, bundle_scenario
from mapfocus.lang.scenario import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "foraging.yaml"
FILES = ["behaviours/foraging.yaml", "behaviours/recruit.yaml", "rules/focus.yaml",
         "rules/foraging.yaml", "rules/messages.yaml", "scenarios/foraging.yaml"]


def without_paths(sc: Scenario) -> Scenario:
    """The scenario with every file path blanked: what must survive a move."""
    types = {n: dataclasses.replace(t, rules=None) for n, t in sc.robot_types.items()}
    return dataclasses.replace(sc, path="", rules="", robot_types=types)


def test_bundle_holds_the_scenario_and_everything_it_imports() -> None:
    b = bundle_scenario(SCENARIO)
    assert sorted(b.files) == FILES
    assert b.scenario == "scenarios/foraging.yaml"
    assert b.files["rules/foraging.yaml"] == (ROOT / "rules" / "foraging.yaml").read_text()


def test_materialized_bundle_loads_the_same_scenario(tmp_path: Path) -> None:
    b = bundle_scenario(SCENARIO)
    path = b.materialize(tmp_path / "w")
    assert path == tmp_path / "w" / "scenarios" / "foraging.yaml"
    moved = load_scenario(path)
    assert moved.rules == str(tmp_path / "w" / "rules" / "foraging.yaml")
    assert without_paths(moved) == without_paths(load_scenario(SCENARIO))
    # Re-bundled from elsewhere, the same content gives the same hash.
    again = bundle_scenario(path)
    assert again.files == b.files and again.content_hash == b.content_hash


@pytest.mark.parametrize("changed", FILES)
def test_content_hash_changes_when_any_file_changes(tmp_path: Path, changed: str) -> None:
    original = bundle_scenario(SCENARIO)
    path = original.materialize(tmp_path)
    target = tmp_path / changed
    target.write_text(target.read_text() + "# an edit\n")
    edited = bundle_scenario(path)
    assert edited.files[changed].endswith("# an edit\n")
    assert edited.content_hash != original.content_hash


def test_a_robot_types_own_rule_file_is_bundled(tmp_path: Path) -> None:
    path = bundle_scenario(SCENARIO).materialize(tmp_path)
    (tmp_path / "rules" / "alt.yaml").write_text((tmp_path / "rules" / "foraging.yaml")
                                                 .read_text())
    text = path.read_text().replace("  forager:\n", "  forager:\n    rules: ../rules/alt.yaml\n")
    path.write_text(text)
    b = bundle_scenario(path)
    assert "rules/alt.yaml" in b.files and "rules/foraging.yaml" in b.files


def test_texts_are_kept_byte_for_byte(tmp_path: Path) -> None:
    path = bundle_scenario(SCENARIO).materialize(tmp_path / "a")
    crlf = path.read_text().replace("\n", "\r\n")
    path.write_bytes(crlf.encode())
    b = bundle_scenario(path)
    assert b.files["scenarios/foraging.yaml"] == crlf
    out = b.materialize(tmp_path / "b")
    assert out.read_bytes() == crlf.encode()
    assert bundle_scenario(out).content_hash == b.content_hash


@pytest.mark.parametrize("bad", ["../evil.yaml", "/etc/passwd", "a/../../b", "a//b", "c:\\x",
                                 "./a", ""])
def test_unsafe_paths_are_refused(bad: str) -> None:
    with pytest.raises(BundleError, match="unsafe path"):
        Bundle({bad: "x"}, bad)


def test_the_scenario_must_be_among_the_files() -> None:
    with pytest.raises(BundleError, match="not among"):
        Bundle({"a.yaml": "x"}, "b.yaml")


def test_bundles_are_data() -> None:
    import pickle

    b = bundle_scenario(SCENARIO)
    copy = pickle.loads(pickle.dumps(b))
    assert copy == b and copy.content_hash == b.content_hash
    # The hash covers which file is the scenario, not only the texts.
    other = Bundle(b.files, "rules/foraging.yaml")
    assert other.content_hash != b.content_hash
