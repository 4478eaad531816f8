"""Regression tests for the bugs found on the way in issue 11.

Each test here failed before its fix: the robot's state never carried its
behaviour, ``behaviour_in`` names were not checked, ``validate .`` counted an
imported file twice, ``choose.utility.closer`` typos validated, ``final:``
read any string with ``bool()``, ``mapfocus graph`` misled on scenarios and
empty files, sibling schema errors hid each other, and ``mapfocus
primitives`` cut descriptions.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mapfocus.cli import main
from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.errors import ConfigError
from mapfocus.focus.metrics import NO_CONTEXT, BehaviourIn
from mapfocus.lang.conditions import compile_condition
from mapfocus.lang.rules import load_rules, load_rules_text
from mapfocus.lang.validate import format_report, validate_paths
from mapfocus.model.focusedmap import FocusedMap
from mapfocus.model.space import Point
from mapfocus.model.worldobject import WorldObject
from mapfocus.robot.actions import RobotContext
from mapfocus.robot.compiler import compile_robot
from mapfocus.sim.kinematic import RobotSpec, ScriptedWorld

ROOT = Path(__file__).resolve().parents[1]
SHIPPED_BEHAVIOURS = ROOT / "behaviours" / "foraging.yaml"


def _codes(text: str, name: str) -> list[tuple[str, int, int, str | None]]:
    with pytest.raises(ConfigError) as caught:
        load_rules_text(text, name)
    return [(d.code, d.mark.line, d.mark.col, d.hint) for d in caught.value.diagnostics]


# -- 1. the robot's state carries the behaviour it runs -----------------------
def test_state_carries_the_committed_behaviour_for_metrics_and_conditions() -> None:
    rules = load_rules(ROOT / "rules" / "foraging.yaml")
    world = ScriptedWorld(items={"i0": (6.0, 6.0)}, robots=[RobotSpec("r0", (1.0, 5.0))], seed=3)
    ctx = RobotContext("r0", world.robot("r0"), FocusedMap(), np.random.default_rng(0))
    brain = compile_robot(rules, ctx)
    assert ctx.state().behaviour is None  # nothing committed yet: idle
    decision = brain.step()
    assert decision.key == "GET-ITEM"
    state = ctx.state()
    assert state.behaviour == "GET-ITEM"
    puck = WorldObject("i0", "item", Point(6.0, 6.0))
    assert BehaviourIn(["GET-ITEM"]).local(puck, state, NO_CONTEXT)
    assert not BehaviourIn(["BRING-ITEM-TO-HOME"]).local(puck, state, NO_CONTEXT)
    condition = compile_condition('me.behaviour == "GET-ITEM"', origin=Mark("<test>"),
                                  types=rules.types, diagnostics=Diagnostics())
    assert condition is not None and condition.test(brain.view)
    brain.commit_key("BRING-ITEM-TO-HOME@supporter")  # the role is not part of the name
    assert ctx.state().behaviour == "BRING-ITEM-TO-HOME"
    brain.commit_key("")
    assert ctx.state().behaviour is None


def test_behaviour_in_names_are_checked_against_the_declared_behaviours(
        tmp_path: Path) -> None:
    text = (f"version: 1\nkind: rules\nimports: [{SHIPPED_BEHAVIOURS}]\n"
            "focus:\n  metrics:\n    item: {any: [{radius: 1.0}, {behaviour_in: [GET-ITEMS]}]}\n"
            "    robot: {behaviour_in: {behaviours: [GET-ITEM, NOPE]}}\n")
    path = tmp_path / "r.yaml"
    path.write_text(text)
    found = _codes(text, str(path))
    assert found[0] == ("unknown-behaviour", 6, 49, "did you mean 'GET-ITEM'?")
    assert found[1][:3] == ("unknown-behaviour", 7, 51)
    assert "GET-ITEM" in (found[1][3] or "")
    assert len(found) == 2
    # Declared names pass, and a file declaring no behaviour is not judged alone.
    path.write_text(text.replace("GET-ITEMS", "GET-ITEM").replace(", NOPE", ""))
    load_rules(path)
    load_rules_text("version: 1\nkind: rules\nfocus:\n  metrics:\n"
                    "    item: {behaviour_in: [search]}\n")


# -- 2. validate . reports an imported file once -----------------------------
def test_validate_dot_reports_an_imported_files_errors_once(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "f.yaml").write_text("version: 1\nkind: rules\nfocus: {metrics: {itme: "
                                     "everywhere}}\n")
    (tmp_path / "g.yaml").write_text("version: 1\nkind: rules\nimports: [f.yaml]\n")
    monkeypatch.chdir(tmp_path)
    report = validate_paths(["."])
    assert report.files == ["f.yaml", "g.yaml"]
    assert [(d.mark.path, d.code) for d in report.errors] == [("f.yaml", "unknown-type")]
    assert format_report(report).splitlines()[-1] == "1 error in 2 files"


# -- 3. choose.utility.closer names a point ------------------------------------
def _selector_file(tmp_path: Path, utility: str, otype: str = "communication") -> Path:
    path = tmp_path / "r.yaml"
    path.write_text(
        f"version: 1\nkind: rules\nimports: [{SHIPPED_BEHAVIOURS}]\n"
        "selector:\n  initial: s\n  states:\n    s:\n      rules:\n"
        "        - when: \"any communication\"\n"
        "          run: BRING-ITEM-TO-HOME\n          role: supporter\n"
        f"          choose: {{options: {{type: {otype}}}, utility: {{closer: {utility}}}}}\n"
        "        - {run: GET-ITEM}\n")
    return path


@pytest.mark.parametrize(("utility", "otype", "code", "hint"), [
    ("positon", "communication", "unknown-attribute", "did you mean 'position'?"),
    ("kind", "communication", "choose-utility", "point attributes of 'communication': position"),
    ("location", "communication", "choose-utility",
     "point attributes of 'communication': position"),
    ("held_by", "item", "choose-utility", "point attributes of 'item': location"),
])
def test_choose_closer_must_name_a_point_of_the_options(
        tmp_path: Path, utility: str, otype: str, code: str, hint: str) -> None:
    path = _selector_file(tmp_path, utility, otype)
    found = _codes(path.read_text(), str(path))
    line = next(i for i, text in enumerate(path.read_text().splitlines()) if "closer" in text)
    column = path.read_text().splitlines()[line].index("closer: ") + len("closer: ") + 1
    assert found == [(code, line + 1, column, hint)]


def test_choose_closer_accepts_point_attributes_and_locations(tmp_path: Path) -> None:
    assert load_rules(_selector_file(tmp_path, "position")).selector is not None
    assert load_rules(_selector_file(tmp_path, "location", "item")).selector is not None


# -- 4. final: is a boolean ----------------------------------------------------
def _final_file(tmp_path: Path, final: str) -> Path:
    path = tmp_path / "final.yaml"
    path.write_text(
        f"version: 1\nkind: rules\nimports: [{SHIPPED_BEHAVIOURS}]\n"
        "selector:\n  initial: a\n  states:\n"
        "    a:\n      rules: [{run: GET-ITEM}]\n      transitions: [{when: \"true\", to: b}]\n"
        f"    b:\n      final: {final}\n      rules: [{{run: GET-ITEM}}]\n")
    return path


def test_final_is_a_boolean_not_any_string(tmp_path: Path) -> None:
    path = _final_file(tmp_path, '"false"')
    found = _codes(path.read_text(), str(path))
    assert [f[:3] for f in found] == [("type", 11, 14)]
    rules = load_rules(_final_file(tmp_path, "true"))
    assert rules.selector is not None and rules.selector.states["b"].final
    # final: false is what it says: a state that cannot be left is reported.
    path = _final_file(tmp_path, "false")
    assert [f[0] for f in _codes(path.read_text(), str(path))] == ["dead-end-state"]


# -- 5. mapfocus graph on scenarios, unknown robots, empty files ----------------
def test_graph_of_a_scenario_says_what_to_graph_instead(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = str(ROOT / "scenarios" / "foraging.yaml")
    assert main(["graph", scenario, "-o", str(tmp_path / "g.json")]) == 1
    err = capsys.readouterr().err
    assert f"{scenario}:6:7: error[graph-scenario]: a scenario has no graph of its own" in err
    assert "rules/foraging.yaml" in err and "--tree" in err and "forager" in err
    assert "one of" not in err and not (tmp_path / "g.json").exists()
    # --tree with one of its robot types draws that robot's compiled tree.
    assert main(["graph", scenario, "--tree", "forager", "-o", str(tmp_path / "t.json")]) == 0
    assert "tree:" in capsys.readouterr().out


def test_graph_tree_checks_the_robot_name(tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    scenario = str(ROOT / "docs" / "examples" / "sentry-scenario.yaml")
    out = str(tmp_path / "t.json")
    assert main(["graph", scenario, "--tree", "sentri", "-o", out]) == 1
    err = capsys.readouterr().err
    assert "error[unknown-robot]: --tree sentri" in err and "did you mean 'sentry'?" in err
    assert err.startswith(f"{scenario}:15:1: ")
    assert main(["graph", scenario, "--tree", "zzz", "-o", out]) == 1
    assert "robot types: scout, sentry; robot ids: east, eye, west" in capsys.readouterr().err
    assert main(["graph", scenario, "--tree", "west", "-o", out]) == 0  # a robot id
    assert "robot west" in Path(out).read_text()


def test_graph_of_a_file_with_nothing_to_draw_says_why(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "g.json"
    assert main(["graph", str(ROOT / "rules" / "focus.yaml"), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "error[nothing-to-draw]" in err and "declares no behaviour and no selector" in err
    assert not out.exists()


# -- 6. sibling errors, ambiguous booleans, unknown roles ----------------------
def _behaviour_errors(tmp_path: Path, body: str) -> list[tuple[str, int, int]]:
    path = tmp_path / "b.yaml"
    path.write_text("version: 1\nkind: behaviours\nllb:\n  GoToHome:\n"
                    "    action: move_to_home\n" + body)
    report = validate_paths([str(path)])
    return [(d.code, d.mark.line, d.mark.col) for d in report.errors]


def test_a_range_error_does_not_hide_a_type_error_beside_it(tmp_path: Path) -> None:
    found = _behaviour_errors(tmp_path, (
        "hlb:\n  RETURN:\n    tree:\n      timeout:\n        seconds: -1\n"
        "        child: {sequence: {memory: 3, children: [GoToHome]}}\n"))
    assert found == [("param-range", 10, 18), ("memory", 11, 36)]


def test_an_ambiguous_boolean_is_reported_with_the_other_errors(tmp_path: Path) -> None:
    found = _behaviour_errors(tmp_path, (
        "    with: {speed: fast}\n"
        "hlb:\n  AGAIN:\n    tree:\n"
        "      retry: {attempts: 2, child: {sequence: {memory: yes, children: [GoToHom]}}}\n"))
    assert [code for code, *_ in found] == ["param-type", "yaml-ambiguous-bool",
                                            "unknown-behaviour"]
    # The YAML error alone still fails the load (no other check could mind `yes`).
    with pytest.raises(ConfigError) as caught:
        load_rules_text("version: 1\nkind: rules\nfocus: {enabled: on}\n")
    assert [d.code for d in caught.value.diagnostics] == ["yaml-ambiguous-bool"]
    # As a key it stays fatal: the key is left out of the tree.
    with pytest.raises(ConfigError) as caught:
        load_rules_text("version: 1\nkind: rules\non: 1\nfocus: {strength: 2}\n")
    assert [d.code for d in caught.value.diagnostics] == ["yaml-ambiguous-bool"]


def test_unknown_role_lists_the_roles_even_with_a_did_you_mean() -> None:
    corpus = ROOT / "tests" / "data" / "language"
    misspelt = ROOT / "tests" / "data" / "protocols" / "cb-misspelt-cb-role.yaml"
    report = validate_paths([str(misspelt), str(corpus / "sel-unknown-role.yaml")])
    hints = {d.mark.path.rsplit("/", 1)[-1]: d.hint for d in report.errors
             if d.code == "unknown-role"}
    assert hints["cb-misspelt-cb-role.yaml"] == (
        "did you mean 'leader'? (CB 'PAIR' has roles: leader, supporter)")
    assert hints["sel-unknown-role.yaml"] == "its roles: leader, supporter"


# -- 7. mapfocus primitives prints descriptions whole -----------------------------
def test_primitives_prints_every_description_whole_and_wrapped(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    from mapfocus.lang.plugins import Plugins

    monkeypatch.setenv("COLUMNS", "80")
    assert main(["primitives"]) == 0
    out = capsys.readouterr().out
    assert max(len(line) for line in out.splitlines()) <= 80
    flat = " ".join(out.split())
    for name, manifest in Plugins.default().actions.items():
        words = " ".join(manifest.doc.split())
        assert f"{name}: {words}" in flat, name  # the whole description, not its first line
        for pname, param in manifest.params.items():
            if param.doc:
                assert " ".join(param.doc.split()) in flat, (name, pname)


def test_an_ambiguous_boolean_in_a_scenario_does_not_mask_its_other_errors(
        tmp_path: Path) -> None:
    text = (ROOT / "scenarios" / "foraging.yaml").read_text()
    text = text.replace("rules: ../rules/foraging.yaml", f"rules: {ROOT / 'rules/foraging.yaml'}")
    text = text.replace("  enabled: true", "  enabled: yes").replace("dt: 0.05", "dt: -1")
    path = tmp_path / "s.yaml"
    path.write_text(text)
    codes = sorted(d.code for d in validate_paths([str(path)]).errors)
    assert codes == ["range", "yaml-ambiguous-bool"]


def test_me_behaviour_comparisons_name_declared_behaviours(tmp_path: Path) -> None:
    path = tmp_path / "mb.yaml"
    path.write_text(
        f"version: 1\nkind: rules\nimports: [{SHIPPED_BEHAVIOURS}]\nconditions:\n"
        "  lead: 'me.behaviour == \"GET-ITEMS\" or me.behaviour in [\"GET-ITEM\", \"NOPE\"]'\n"
        "selector:\n  initial: s\n  states:\n    s:\n      rules:\n"
        "        - {when: \"me.behaviour != 'BRING-ITEM-TO-HOM'\", run: GET-ITEM}\n"
        "        - {run: GET-ITEM}\n")
    found = [(code, line, col, (hint or "")[:40]) for code, line, col, hint in
             _codes(path.read_text(), str(path))]
    assert found == [("unknown-behaviour", 5, 26, "did you mean 'GET-ITEM'?"),
                     ("unknown-behaviour", 5, 70, "declared behaviours: AnswerNo, AnswerYes"),
                     ("unknown-behaviour", 11, 35, "did you mean 'BRING-ITEM-TO-HOME'?")]
    load_rules(ROOT / "rules" / "foraging.yaml")  # the shipped files pass
