"""Scenario files: what the shipped one loads to, overrides, the team's robots.

The diagnostics of invalid scenario files are in ``test_scenario_corpus.py``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from mapfocus.diagnostics import Diagnostics, Mark
from mapfocus.errors import ConfigError
from mapfocus.lang.scenario import (
    ArenaSpec,
    CameraSpec,
    ControlSpec,
    FocusSpec,
    GpsSpec,
    GripperSpec,
    ItemsSpec,
    RadioSpec,
    RangeSpec,
    RobotEntry,
    RobotType,
    Scenario,
    TaskSpec,
    TeamSpec,
    check_scenario,
    load_scenario,
    load_scenario_text,
)

REPO = Path(__file__).resolve().parent.parent
SHIPPED = REPO / "scenarios" / "foraging.yaml"
RULES = str(REPO / "rules" / "foraging.yaml")
HEADER = "version: 1\nkind: scenario\nname: t\nrules: rules/foraging.yaml\n"


def _text(body: str) -> Scenario:
    with contextlib.chdir(REPO):
        return load_scenario_text(HEADER + body, "t.yaml")


# -- the shipped scenario ---------------------------------------------------------


def test_shipped_scenario_values() -> None:
    sc = load_scenario(SHIPPED)
    assert sc.name == "foraging"
    assert sc.path == str(SHIPPED)
    assert sc.rules == RULES and os.path.isabs(sc.rules)
    # The paper's case study: a 10 x 10 m arena, home in a corner, items scattered.
    assert (sc.arena.width, sc.arena.height, sc.arena.home_corner) == (10.0, 10.0, "sw")
    assert sc.items.positions is None and sc.items.count > 0
    assert sc.team.members is None and sc.team.mix == ("forager",)
    assert sc.focus.enabled is True
    # Every value is what the file says (tuned values may change; the mapping may not).
    doc = yaml.safe_load(SHIPPED.read_text())
    assert (sc.seed, sc.time_limit, sc.dt) == (doc["seed"], doc["time_limit"], doc["dt"])
    home = doc["arena"]["home"]
    assert sc.arena == ArenaSpec(*map(float, doc["arena"]["size"]), home["corner"],
                                 float(home["size"]), ArenaSpec().wall_thickness)
    assert sc.items == ItemsSpec(**doc["items"])
    # The carry rule's kinds the file leaves out come from the declarations' support:.
    assert sc.task == TaskSpec(**doc["task"], **HANDSHAKE_KINDS)
    assert sc.focus == FocusSpec(**doc["focus"])
    assert sc.radio == RadioSpec(**doc["radio"])
    spec = doc["robot_types"]["forager"]
    sensors = spec["sensors"]
    assert sc.robot_types == {"forager": RobotType(
        "forager", radius=spec["radius"], mass=spec["mass"], max_speed=spec["max_speed"],
        rules=None, gps=GpsSpec(**sensors["gps"]), gripper=GripperSpec(**sensors["gripper"]),
        range=RangeSpec(**sensors["range"]), camera=CameraSpec(**{  # degrees in the file
            **sensors["camera"], "fov": math.radians(sensors["camera"]["fov"])}),
        control=ControlSpec(**spec["control"]))}
    assert sc.team == TeamSpec(size=doc["team"]["size"], mix=("forager",), members=None)
    assert [(r.id, r.type) for r in sc.robots()] == [
        ("r0", "forager"), ("r1", "forager"), ("r2", "forager"), ("r3", "forager")]
    assert sc.rules_for("forager") == RULES


def test_numbers_are_floats_and_paths_resolve_from_the_scenario_file(tmp_path: Path) -> None:
    sc = load_scenario(SHIPPED)
    forager = sc.robot_types["forager"]
    for value in (sc.time_limit, sc.arena.width, sc.items.radius, forager.camera.fov,
                  forager.max_speed, sc.radio.bandwidth):
        assert type(value) is float
    # The same file from elsewhere: the rule path still resolves next to it.
    with contextlib.chdir(tmp_path):
        assert load_scenario(os.path.relpath(SHIPPED, tmp_path)).rules == RULES


def test_loading_is_independent_of_key_order_and_type_order() -> None:
    a = _text("robot_types:\n  b: {radius: 0.2}\n  a: {}\nteam: {size: 3}\n")
    b = _text("team: {size: 3}\nrobot_types:\n  a: {}\n  b: {radius: 0.2}\n")
    assert dataclasses.replace(a, path="x") == dataclasses.replace(b, path="x")
    assert list(a.robot_types) == ["a", "b"]
    assert a.team.mix == ("a", "b")  # omitted mix: every type, sorted
    assert [(r.id, r.type) for r in a.robots()] == [("r0", "a"), ("r1", "b"), ("r2", "a")]


def test_defaults_are_the_dataclass_defaults() -> None:
    sc = _text("robot_types: {bot: {}}\n")
    assert sc.arena == ArenaSpec()
    assert sc.items == ItemsSpec()
    assert sc.radio == RadioSpec() and sc.focus == FocusSpec()
    assert sc.task == TaskSpec(**HANDSHAKE_KINDS)
    assert sc.robot_types == {"bot": RobotType("bot")}
    assert (sc.seed, sc.time_limit, sc.dt) == (0, 1200.0, 0.05)
    assert sc.team == TeamSpec(size=4, mix=("bot",))


def test_partial_sensor_settings_keep_the_other_defaults() -> None:
    sc = _text("robot_types:\n  bot:\n    sensors:\n      camera: {fov: 90, forget: []}\n"
               "      range: {count: 8}\n")
    bot = sc.robot_types["bot"]
    assert bot.camera == CameraSpec(fov=math.radians(90.0), forget=())
    assert bot.range == RangeSpec(count=8)
    assert bot.gps == GpsSpec() and bot.gripper == GripperSpec()


def test_item_positions_give_the_count() -> None:
    sc = _text("items: {positions: [[3, 4], [5, 5.5]]}\nrobot_types: {bot: {}}\n")
    assert sc.items.positions == ((3.0, 4.0), (5.0, 5.5))
    assert sc.items.count == 2


def test_explicit_members_and_a_type_of_its_own_rules() -> None:
    sc = _text(
        "robot_types:\n  bot: {}\n  scout: {radius: 0.1, rules: rules/foraging.yaml}\n"
        "team:\n  members:\n"
        "    - {id: zed, type: bot, position: [5, 5], heading: 1.5}\n"
        "    - {id: alpha, type: scout}\n")
    assert sc.team.size == 2 and sc.team.mix == ()
    assert sc.robots() == (RobotEntry("alpha", "scout"),
                           RobotEntry("zed", "bot", (5.0, 5.0), 1.5))
    assert sc.rules_for("scout") == RULES
    assert sc.rules_for("bot") == RULES


_TEAM = "robot_types: {bot: {}}\n"
#: The carry rule's kinds by the support: of rules/messages.yaml.
HANDSHAKE_KINDS = {"opened_by": "confirm", "declared_by": "heartbeat", "ended_by": ("release",)}


def test_the_carry_rule_is_read_from_the_task_section() -> None:
    sc = _text(_TEAM + "task:\n  supporters: 2\n  support_radius: 0.9\n"
               "  opened_by: confirm\n  declared_by: answer_yes\n"
               "  ended_by: [release, dismiss]\n")
    assert sc.task == TaskSpec(support_radius=0.9, supporters=2, opened_by="confirm",
                               declared_by="answer_yes", ended_by=("release", "dismiss"))
    # Omitted: the messages whose declaration says support: (the handshake's in
    # rules/messages.yaml), one supporter -- today's rule.
    assert _text(_TEAM).task == TaskSpec(1.2, 1, **HANDSHAKE_KINDS)


def test_the_carry_rule_names_declared_messages_with_the_fields_it_reads() -> None:
    sink = Diagnostics()
    text = HEADER + _TEAM + ("task:\n  supporters: 0\n  declared_by: heartbeet\n"
                             "  opened_by: answer_yes\n  ended_by: [release, goodbye]\n")
    with contextlib.chdir(REPO):
        assert check_scenario("t.yaml", sink, text=text) is None
    assert [d.format() for d in sink.sorted()] == [
        "t.yaml:7:15: error[range]: expected a number >= 1, got 0 (at task.supporters)",
        "t.yaml:8:16: error[unknown-message]: task.declared_by names message 'heartbeet', "
        "which no rule file of the team declares (at task.declared_by); "
        "did you mean 'heartbeat'?",
        "t.yaml:9:14: error[carry-message-fields]: task.opened_by names message "
        "'answer_yes', which has no field 'concerns': the carry rule reads call, concerns "
        "off it (at task.opened_by); add concerns to the fields of 'answer_yes', or name "
        "another message",
        "t.yaml:10:23: error[unknown-message]: task.ended_by names message 'goodbye', which "
        "no rule file of the team declares (at task.ended_by[1]); declared: answer_no, "
        "answer_yes, confirm, dismiss, heartbeat, help_call, release",
    ]


def test_invalid_text_raises_config_error_with_positions() -> None:
    with pytest.raises(ConfigError) as caught:
        _text("robot_types: {bot: {max_sped: 1}}\nteam: {mix: [bto]}\n")
    assert [(d.code, d.mark.line, d.hint) for d in caught.value.diagnostics] == [
        ("unknown-key", 5, "did you mean 'max_speed'?"),
        ("unknown-robot-type", 6, "did you mean 'bot'?"),
    ]
    assert str(caught.value).startswith("t.yaml:5:21: error[unknown-key]: ")


def test_check_scenario_leaves_other_diagnostics_alone() -> None:
    sink = Diagnostics()
    sink.error(Mark("other.yaml"), "x", "before")
    assert check_scenario(SHIPPED, sink) is not None
    assert [d.mark for d in sink.items] == [Mark("other.yaml")]


# -- overrides ------------------------------------------------------------------------


def test_overrides() -> None:
    sc = load_scenario(SHIPPED)
    over = sc.with_overrides(robots=12, items=3, seed=9, focus=False, strength=0.5)
    assert over.team.size == 12 and len(over.robots()) == 12
    assert (over.items.count, over.items.positions, over.seed) == (3, None, 9)
    assert over.focus == FocusSpec(enabled=False, strength=0.5)
    assert sc.team.size == 4 and sc.seed == 1  # the original is unchanged
    assert sc.with_overrides() == sc


def test_items_override_drops_explicit_positions() -> None:
    sc = _text("items: {positions: [[3, 4]]}\nrobot_types: {bot: {}}\n")
    assert sc.with_overrides(items=5).items == dataclasses.replace(
        sc.items, count=5, positions=None)


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"robots": 0}, "--robots"), ({"items": -1}, "--items"), ({"strength": 1.5}, "--strength"),
])
def test_override_out_of_range(kwargs: dict[str, float], needle: str) -> None:
    with pytest.raises(ValueError, match=needle):
        load_scenario(SHIPPED).with_overrides(**kwargs)  # type: ignore[arg-type]


def test_robots_override_refused_for_a_member_list() -> None:
    sc = _text("robot_types: {bot: {}}\nteam: {members: [{id: a, type: bot}]}\n")
    with pytest.raises(ValueError, match="explicit member list"):
        sc.with_overrides(robots=3)


# -- robots(): ids and order ------------------------------------------------------


def test_robot_ids_are_zero_padded_so_that_sorting_keeps_the_index_order() -> None:
    sc = Scenario("x", robot_types={"a": RobotType("a"), "b": RobotType("b")},
                  team=TeamSpec(size=12, mix=("a", "b")))
    robots = sc.robots()
    assert [r.id for r in robots][:3] == ["r00", "r01", "r02"]
    assert robots[-1] == RobotEntry("r11", "b")
    assert [r.type for r in robots] == ["a", "b"] * 6


_ids = st.text(alphabet="abcxyz019_-", min_size=1, max_size=6)


@given(size=st.integers(min_value=1, max_value=300),
       mix=st.lists(st.sampled_from(["a", "b", "c"]), min_size=1, max_size=4))
def test_robots_from_size_are_sorted_unique_and_cycle_the_mix(size: int, mix: list[str]) -> None:
    sc = Scenario("x", robot_types={t: RobotType(t) for t in "abc"},
                  team=TeamSpec(size=size, mix=tuple(mix)))
    robots = sc.robots()
    ids = [r.id for r in robots]
    assert len(robots) == size
    assert ids == sorted(ids) and len(set(ids)) == size
    assert [r.type for r in robots] == [mix[k % len(mix)] for k in range(size)]


@given(st.lists(_ids, min_size=1, max_size=20, unique=True), st.randoms())
def test_robots_from_members_are_sorted_and_independent_of_order(
    ids: list[str], rnd: object
) -> None:
    members = [RobotEntry(i, "a") for i in ids]
    shuffled = list(members)
    rnd.shuffle(shuffled)  # type: ignore[attr-defined]
    a = Scenario("x", team=TeamSpec(members=tuple(members)))
    b = Scenario("x", team=TeamSpec(members=tuple(shuffled)))
    assert a.robots() == b.robots()
    got = [r.id for r in a.robots()]
    assert got == sorted(ids) and len(set(got)) == len(got)
