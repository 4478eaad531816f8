"""Files that validated and then broke ``run`` (issue 13), one regression test each.

Each case is the shipped foraging scenario (or rule file) with one value
changed, checked the way ``mapfocus validate`` checks it: validation is the
promise that a run will start, so each of these must now be a located error
(or, for a team too small to carry, a located warning).
"""

from __future__ import annotations

import dataclasses
import math
import pickle
import re
import shutil
import time
import warnings
from pathlib import Path

import pytest

from mapfocus import (
    EVERYWHERE,
    Insert,
    Point,
    RobotState,
    WorldModeler,
    WorldObject,
    load_rules_text,
)
from mapfocus.cli import main
from mapfocus.diagnostics import Diagnostic
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import MapFocuser
from mapfocus.focus.metrics import FieldOfView, Radius
from mapfocus.focus.small import FastMapFocuser
from mapfocus.lang.validate import validate_paths

ROOT = Path(__file__).parent.parent
SCENARIO = (ROOT / "scenarios" / "foraging.yaml").read_text(encoding="utf-8")
FOCUS_RULES = (ROOT / "rules" / "focus.yaml").read_text(encoding="utf-8")


def scenario(tmp_path: Path, old: str, new: str, *, rules: str | None = None) -> Path:
    """The shipped scenario with ``old`` replaced by ``new`` (once), in a copy of
    the shipped tree under ``tmp_path``; ``rules``: rules/focus.yaml's text there."""
    assert SCENARIO.count(old) == 1, old
    for folder in ("rules", "behaviours"):
        shutil.copytree(ROOT / folder, tmp_path / folder, dirs_exist_ok=True)
    if rules is not None:
        (tmp_path / "rules" / "focus.yaml").write_text(rules, encoding="utf-8")
    (tmp_path / "scenarios").mkdir(exist_ok=True)
    path = tmp_path / "scenarios" / "s.yaml"
    path.write_text(SCENARIO.replace(old, new), encoding="utf-8")
    return path


def problems(path: Path) -> list[Diagnostic]:
    return [d for d in validate_paths([path]).diagnostics if d.code != "schema-comment"]


def line_of(path: Path, needle: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if needle in line)


# -- sensor periods -------------------------------------------------------------------------
@pytest.mark.parametrize(("device", "old", "period"), [
    ("gps", "gps: {period: 0.1,", "1e-9"),
    ("range", "range: 1.0, period: 0.05,", "1e-9"),
    ("range", "range: 1.0, period: 0.05,", "0.0000000001"),
    ("camera", "range: 3.0, period: 0.2,", "1e-10"),
    ("camera", "range: 3.0, period: 0.2,", "0.01"),
])
def test_a_sensor_period_shorter_than_a_physics_step_is_a_located_error(
        tmp_path: Path, device: str, old: str, period: str) -> None:
    path = scenario(tmp_path, old, old.replace(re.findall(r"period: [0-9.]+", old)[0],
                                               f"period: {period}"))
    (d,) = problems(path)
    assert (d.code, d.key_path) == ("sensor-period", f"robot_types.forager.sensors.{device}.period")
    assert d.mark.line == line_of(path, f"period: {period}")
    assert "dt = 0.05 s" in d.message and "0.05" in (d.hint or "")


def test_a_period_the_runtime_cannot_hold_is_refused_by_run_too(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = scenario(tmp_path, "range: 1.0, period: 0.05,", "range: 1.0, period: 1e-10,")
    assert main(["run", str(path), "--time-limit", "1", "--quiet", "--json"]) == 1
    err = capsys.readouterr().err
    assert "error[sensor-period]" in err and f"{path}:" in err and "rounds to 0 ns" not in err


def test_a_sensor_period_of_one_step_is_fine(tmp_path: Path) -> None:
    path = scenario(tmp_path, "range: 3.0, period: 0.2,", "range: 3.0, period: 0.05,")
    assert problems(path) == []


def test_dt_has_a_lower_bound(tmp_path: Path) -> None:
    path = scenario(tmp_path, "dt: 0.05 ", "dt: 1e-9 ")
    (d,) = [d for d in problems(path) if d.key_path == "dt"]
    assert d.code == "range" and "[0.001, 0.2]" in d.message


# -- noise ----------------------------------------------------------------------------------
@pytest.mark.parametrize(("old", "key"), [
    ("period: 0.1, noise: 0.0", "gps"), ("period: 0.05, noise: 0.0", "range")])
@pytest.mark.parametrize("noise", ["1e300", "1.7e308", ".inf", "1001"])
def test_huge_sensor_noise_is_a_located_error(tmp_path: Path, old: str, key: str,
                                              noise: str) -> None:
    path = scenario(tmp_path, old, old.replace("noise: 0.0", f"noise: {noise}"))
    (d,) = problems(path)
    assert (d.code, d.key_path) == ("range", f"robot_types.forager.sensors.{key}.noise")


def test_the_largest_noise_allowed_runs_without_a_numpy_warning(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = scenario(tmp_path, "period: 0.1, noise: 0.0", "period: 0.1, noise: 1000")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["run", str(path), "--time-limit", "2", "--robots", "2", "--quiet",
                     "--json"]) == 0
    assert capsys.readouterr().err == ""


# -- infinite distances in focus metrics ----------------------------------------------------
@pytest.mark.parametrize(("old", "new", "key"), [
    ("radius: {distance: 2.0, dims: 2}", "radius: {distance: .inf, dims: 2}",
     "focus.metrics.robot.radius.distance"),
    ("radius: {distance: 1.0, dims: 2}", "fov: {angle: 90, range: .inf}",
     "focus.metrics.obstacle.fov.range"),
    ("ttl: 30", "ttl: .nan", "focus.metrics.item.any[1].all[1].ttl"),
])
def test_an_infinite_metric_parameter_is_a_located_error(tmp_path: Path, old: str, new: str,
                                                        key: str) -> None:
    assert FOCUS_RULES.count(old) == 1
    path = scenario(tmp_path, "seed: 1", "seed: 1", rules=FOCUS_RULES.replace(old, new))
    (d,) = problems(path)
    assert (d.code, d.key_path) == ("param-range", key)
    assert "finite" in d.message and d.mark.path.endswith("rules/focus.yaml")


TYPES = load_rules_text("version: 1\nkind: rules\n"
                        "focus: {metrics: {item: everywhere, communication: everywhere}}\n").types


@pytest.mark.parametrize("focuser_class", [MapFocuser, FastMapFocuser])
@pytest.mark.parametrize("metric", [Radius(math.inf), FieldOfView(360, math.inf),
                                    Radius(2.0).scaled(1e-320)])
def test_the_library_refocuses_with_an_unbounded_distance(
        focuser_class: type[MapFocuser], metric: Radius) -> None:
    """An infinite distance is "every distance": no OverflowError from the grid."""
    wm = WorldModeler(types=TYPES)
    wm.apply([Insert(WorldObject("near", "item", Point(1.0, 0.5))),
              Insert(WorldObject("far", "item", Point(1e6, -3e5))),
              Insert(WorldObject("call", "communication", EVERYWHERE))])
    focuser = focuser_class(wm.view, FocusConfig(metrics={"item": metric}),
                            RobotState("r1", Point(0.0, 0.0)))
    focuser.refocus()
    wm.apply([Insert(WorldObject("new", "item", Point(-4.0, 7.0)))])
    focuser.refocus(RobotState("r1", Point(0.5, 0.5)))  # incremental: the grid's path
    assert sorted(o.id for o in focuser.focused_map) == ["call", "far", "near", "new"]


# -- teams and items that cannot be placed --------------------------------------------------
@pytest.mark.parametrize(("old", "new", "code", "key"), [
    ("size: 4\n", "size: 500\n", "robots-do-not-fit", "team:"),
    ("count: 10\n", "count: 900\n", "items-do-not-fit", "count:"),
    ("radius: 0.15                  # m", "radius: 4.0", "robots-do-not-fit", "team:"),
])
def test_validate_runs_the_placement_check_of_the_run(tmp_path: Path, old: str, new: str,
                                                      code: str, key: str) -> None:
    path = scenario(tmp_path, old, new)
    (d,) = problems(path)
    assert d.code == code
    assert d.mark.line == line_of(path, "size: 500" if "500" in new else
                                  "count: 900" if "900" in new else "size: 4")


def test_a_tiny_arena_is_a_located_error(tmp_path: Path) -> None:
    path = scenario(tmp_path, "size: [10, 10]", "size: [0.6, 0.6]")
    assert [d.code for d in problems(path)] == ["home-too-large"]
    path = scenario(tmp_path, "home: {corner: sw, size: 2.0}", "home: {corner: sw, size: 0.1}")
    path.write_text(path.read_text().replace("size: [10, 10]", "size: [0.6, 0.6]"))
    assert {d.code for d in problems(path)} <= {"robots-do-not-fit", "items-do-not-fit",
                                                "items-margin-too-large", "items-no-room"}
    assert problems(path)


def test_layout_error_is_a_project_error_that_crosses_processes() -> None:
    from mapfocus.errors import MapFocusError
    from mapfocus.model.layout import LayoutError

    error = LayoutError("s.yaml", "cannot place 5 robots in the arena", part="robots")
    again = pickle.loads(pickle.dumps(error))
    assert isinstance(again, MapFocusError)
    assert (again.where, again.reason, again.part, str(again)) == (
        "s.yaml", "cannot place 5 robots in the arena", "robots",
        "s.yaml: cannot place 5 robots in the arena")


# (--vary items=5,900 and --set items=900 take the same path, at twice the cost.)
def test_experiment_refuses_a_combination_that_cannot_be_placed_before_any_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "r.sqlite"
    code = main(["experiment", str(ROOT / "scenarios" / "foraging.yaml"), "--team-sizes", "4,500",
                 "--seeds", "1", "--time-limit", "1", "--workers", "1", "--db", str(db),
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "cannot" in err and "in the arena (the run with robots=" in err
    assert "foraging.yaml" in err and not db.exists()


# -- a rule file without a selector ---------------------------------------------------------
def test_a_rule_file_without_a_selector_is_located_at_the_key_naming_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = scenario(tmp_path, "rules: ../rules/foraging.yaml", "rules: ../rules/focus.yaml")
    (d,) = problems(path)
    assert (d.code, d.key_path, d.mark.line) == ("rules-no-selector", "rules",
                                                 line_of(path, "rules: ../rules/focus.yaml"))
    assert main(["run", str(path), "--time-limit", "1", "--quiet"]) == 1
    assert "error[rules-no-selector]" in capsys.readouterr().err


# -- a team too small to carry --------------------------------------------------------------
def test_a_one_robot_team_gets_a_located_warning(tmp_path: Path) -> None:
    path = scenario(tmp_path, "size: 4\n", "size: 1\n")
    report = validate_paths([path])
    (d,) = [d for d in report.diagnostics if d.code == "team-too-small"]
    assert report.ok and d.severity == "warning"
    assert (d.key_path, d.mark.line) == ("team.size", line_of(path, "size: 1"))
    assert "needs 2" in d.message


def test_a_team_of_two_gets_no_warning_unless_two_supporters_are_needed(
        tmp_path: Path) -> None:
    path = scenario(tmp_path, "size: 4\n", "size: 2\n")
    assert problems(path) == []
    path.write_text(path.read_text().replace("support_radius: 1.2", "support_radius: 1.2\n"
                                             "  supporters: 2"))
    assert [d.code for d in problems(path)] == ["team-too-small"]


def test_the_layout_of_a_body_wider_than_the_arena_is_a_layout_error() -> None:
    """The library's layout, not only validate: numpy's "high - low < 0" before."""
    from mapfocus.lang.scenario import ArenaSpec, ItemsSpec, RobotType, Scenario, TeamSpec
    from mapfocus.model import layout

    wide = Scenario("wide", robot_types={"bot": RobotType("bot", radius=4.0)},
                    team=TeamSpec(size=2), arena=ArenaSpec(width=6, height=6, home_size=1),
                    items=ItemsSpec(count=0))
    problem = layout.check(wide)
    assert isinstance(problem, layout.LayoutError) and problem.part == "robots"
    packed = dataclasses.replace(wide, robot_types={"bot": RobotType("bot")},
                                 items=ItemsSpec(count=3, margin=3.5))
    problem = layout.check(packed)
    assert isinstance(problem, layout.LayoutError) and problem.part == "items"


def test_an_impossible_crowd_is_refused_without_drawing_every_body() -> None:
    from mapfocus.lang.scenario import RobotType, Scenario, TeamSpec
    from mapfocus.model import layout

    crowd = Scenario("crowd", robot_types={"bot": RobotType("bot")}, team=TeamSpec(size=20_000))
    started = time.perf_counter()
    problem = layout.check(crowd)
    assert problem is not None and problem.reason == "cannot place 20000 robots in the arena"
    assert time.perf_counter() - started < 1.0  # 10,000 draws per robot took minutes


def test_run_with_too_few_robots_for_the_carry_rule_warns(
        capsys: pytest.CaptureFixture[str]) -> None:
    """``validate`` warns of a team too small to carry (team-too-small);
    ``run --robots 1`` makes such a team on the command line and says so too,
    then runs (a warning, not an error)."""
    from mapfocus.cli import main

    shipped = str(ROOT / "scenarios" / "foraging.yaml")
    assert main(["run", shipped, "--robots", "1", "--time-limit", "1",
                 "--quiet", "--json"]) == 0
    err = capsys.readouterr().err
    assert "warning: a team of 1 robot can never carry an item" in err
    assert main(["run", shipped, "--robots", "2", "--time-limit", "1",
                 "--quiet", "--json"]) == 0
    assert "can never carry" not in capsys.readouterr().err


@pytest.mark.parametrize("noise", [1e308, math.inf, math.nan, -1.0])
def test_a_sensor_spec_built_in_python_refuses_an_unusable_noise(noise: float) -> None:
    """The file's schema bounds noise at NOISE_MAX; a spec built in Python is
    refused the same way at once, not as an overflow in the simulator."""
    from mapfocus.lang.scenario import NOISE_MAX, GpsSpec, RangeSpec

    for spec in (GpsSpec, RangeSpec):
        with pytest.raises(ValueError, match="sensor noise must be in"):
            spec(noise=noise)
        assert spec(noise=NOISE_MAX).noise == NOISE_MAX
