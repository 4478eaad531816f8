"""Issue 16, point 2: radio retention, the accepted message age and background
traffic, declared in YAML and reachable from sweeps.

Short runs (4 robots, 10-25 simulated seconds, in this process). The
shipped scenario's trace with the defaults is checked whole by
tests/test_protocols.py (FORAGING_SHA); here a scenario that declares every
new option at its neutral value must give the very trace of one that
declares none.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from mapfocus.cli import main
from mapfocus.diagnostics import Diagnostics
from mapfocus.errors import ConfigError
from mapfocus.experiments.overrides import kind_of, parse_override
from mapfocus.lang.conditions import MapView
from mapfocus.lang.rules import check_rules, load_rules
from mapfocus.lang.scenario import RadioSpec, Scenario, load_scenario, load_scenario_text
from mapfocus.model.messages import Message, as_world_object
from mapfocus.model.robotstate import RobotState
from mapfocus.robot.team import ENGINES, Team, TeamOptions
from mapfocus.sim.run import load_team_rules, run_scenario
from mapfocus.sim.world import SimWorld

ROOT = Path(__file__).resolve().parents[1]
SCENARIO_PATH = ROOT / "scenarios" / "foraging.yaml"
SCENARIO = load_scenario(SCENARIO_PATH)
RULES = ROOT / "rules" / "foraging.yaml"


def _team(sc: Scenario, engine: str = "fast") -> tuple[SimWorld, Team[SimWorld]]:
    world = SimWorld(sc, engine=engine)
    return world, Team.build(load_team_rules(sc), world, seed=sc.seed,
                             options=TeamOptions.for_scenario(sc, engine=engine))


def _comms(team: Team[SimWorld], rid: str) -> list[float]:
    """The timestamps (sent at) of ``rid``'s communication objects."""
    return [o.timestamp for o in team.members[rid].modeler.view.snapshot().serial()
            if o.type == "communication"]


# -- the defaults ----------------------------------------------------------------------

def test_the_new_options_at_their_neutral_values_change_nothing() -> None:
    text = SCENARIO_PATH.read_text() + (
        "\nparams: {help_call_age: 3}\nbackground_traffic: {rate: 0, kind: chatter}\n"
        "dynamic_items: {relocate_rate: 0, vanish_rate: 0}\n")
    text = text.replace("radio:\n", "radio:\n  retention: 30\n", 1)
    assert "retention: 30" in text
    declared = load_scenario_text(text, str(SCENARIO_PATH))
    assert declared.radio.retention == 30.0 and declared.params == (("help_call_age", 3.0),)
    overridden = SCENARIO.with_overrides(radio_retention=30, background_rate=0,
                                         relocate_rate=0, vanish_rate=0,
                                         params={"help_call_age": 3})
    runs = [run_scenario(sc, time_limit=20.0).summary() for sc in (SCENARIO, declared,
                                                                   overridden)]
    assert len({r["trace_sha256"] for r in runs}) == 1
    assert "background_messages" not in runs[0] and "vanished" not in runs[0]


def test_the_shipped_conditions_read_the_parameter_and_keep_the_literal_three() -> None:
    rules = load_rules(RULES)
    assert rules.param_values == {"help_call_age": 3.0}
    rule = rules.selector.states["searching"].rules[0] if rules.selector else None
    assert rule is not None and rule.when is not None and rule.choose is not None
    # What runs is the condition the file held before the parameter existed.
    assert rule.when.condition.text.endswith("age < 3")
    assert rule.choose.where.text.endswith("age < 3")
    assert "$help_call_age" in RULES.read_text()


# -- retention -------------------------------------------------------------------------

@pytest.mark.parametrize("retention", [4.0, 8.0])
def test_messages_leave_the_world_model_at_the_retention_and_not_before(
        retention: float) -> None:
    sc = SCENARIO.with_overrides(radio_retention=retention, background_rate=20, focus=False)
    world, team = _team(sc)
    oldest: list[float] = []
    while world.now < 14.0:
        team.step()
        # The radio was read at the step's start, one step before world.now.
        ages = [world.now - sc.dt - t for t in _comms(team, "r0")]
        assert max(ages, default=0.0) <= retention + 1e-9, world.now  # never older
        oldest.append(max(ages, default=0.0))
    # ... and kept until then: from the retention on, one almost that old is there.
    steady = oldest[round((retention + 1.0) / sc.dt):]
    assert min(steady) >= retention - 0.5


def test_retention_is_declared_in_the_radio_section_with_a_located_error() -> None:
    assert RadioSpec().retention == 30.0
    bad = SCENARIO_PATH.read_text().replace("radio:\n", "radio:\n  retention: -3\n", 1)
    with pytest.raises(ConfigError) as caught:
        load_scenario_text(bad, str(SCENARIO_PATH))
    (d,) = caught.value.diagnostics
    assert (d.code, d.key_path) == ("radio-retention", "radio.retention")
    assert d.mark.line == bad.splitlines().index("  retention: -3") + 1


# -- the accepted age ------------------------------------------------------------------

def _help_call(age: float, now: float = 10.0) -> tuple[MapView, float]:
    msg = Message("help_call", "r1", None, {"call": "r1/1", "concerns": "i0",
                                            "position": (1.0, 1.0)}, sent_at=now - age, seq=1)
    return MapView([as_world_object(msg)], RobotState("r0", time=now)), now


@pytest.mark.parametrize(("accepted", "age", "answered"),
                         [(None, 2.0, True), (None, 4.0, False), (1.0, 2.0, False),
                          (5.0, 4.0, True)])
def test_the_age_parameter_changes_what_help_called_accepts(
        accepted: float | None, age: float, answered: bool) -> None:
    sc = SCENARIO if accepted is None else SCENARIO.with_overrides(
        params={"help_call_age": accepted})
    rules = load_team_rules(sc)["r0"]
    assert rules.selector is not None
    rule = rules.selector.states["searching"].rules[0]
    assert rule.when is not None and rule.choose is not None
    view, _ = _help_call(age)
    assert rule.when.condition.test(view) is answered
    # The game's options are the same calls.
    assert rule.choose.where.test(view) is answered


def test_the_age_parameter_reaches_sweeps_as_a_typed_override() -> None:
    assert kind_of("params.help_call_age", SCENARIO) == "float"
    assert parse_override("params.help_call_age", "5", SCENARIO) == 5.0
    for name in ("radio_retention", "background_rate", "relocate_rate", "vanish_rate"):
        assert kind_of(name) == "float"
    with pytest.raises(ValueError, match="did you mean 'help_call_age'"):
        SCENARIO.with_overrides(params={"help_call_ag": 5.0})
    with pytest.raises(ValueError, match=r"params\.help_call_age: expected a number >= 0"):
        SCENARIO.with_overrides(params={"help_call_age": -1.0})


def test_rule_parameters_have_located_errors_of_their_own() -> None:
    text = RULES.read_text()
    cases = {
        "default of the wrong kind": (text.replace("default: 3, min: 0", "default: soon, min: 0"),
                                      "param-default"),
        "default out of bounds": (text.replace("default: 3, min: 0", "default: -1, min: 0"),
                                  "param-default"),
        "unknown kind": (text.replace("{kind: float, default: 3", "{kind: flaot, default: 3"),
                         "enum"),
        "misspelled in a condition": (text.replace("age < $help_call_age\"\n",
                                                   "age < $help_call_agee\"\n", 1),
                                      "cond-unknown-param"),
    }
    for name, (broken, code) in cases.items():
        assert broken != text, name
        sink = Diagnostics()
        assert check_rules(RULES, sink, text=broken) is None, name
        codes = [d.code for d in sink.items]
        assert codes and codes[0] == code, (name, [d.format() for d in sink.items])
        assert all(d.mark.path == str(RULES) and d.mark.line > 0 for d in sink.items), name
    sink = Diagnostics()
    assert check_rules(RULES, sink, params={"help_call_ag": 1.0}) is None
    assert [d.code for d in sink.items] == ["unknown-param"]
    assert "did you mean 'help_call_age'" in sink.items[0].format()


# -- background traffic ----------------------------------------------------------------

def test_background_traffic_arrives_at_the_declared_rate() -> None:
    rate, seconds = 50.0, 20.0
    sc = SCENARIO.with_overrides(background_rate=rate)
    world = SimWorld(sc)  # no team: the world's radio alone
    events: list[str] = []
    while world.now < seconds - 1e-9:
        world.step()
        events += world.take_events()
    sent = [e for e in events if e.startswith("send bg:")]
    assert world.background is not None and world.background.sent == len(sent)
    mean = rate * seconds  # Poisson: variance = mean; 4.5 sd is a 1-in-100000 miss
    assert abs(len(sent) - mean) <= 4.5 * math.sqrt(mean), len(sent)
    assert all(e.endswith(" chatter to *") for e in sent)
    # Arena-wide range, no loss: every message reaches every robot (but those
    # still in flight at the end: the latency is one step).
    delivered = [e for e in events if e.startswith("deliver bg:")]
    in_flight = sum(len(v) for v in world.radio._in_flight.values())
    assert len(delivered) + in_flight == len(sent) * len(world.robots)


def test_range_and_loss_apply_to_background_traffic() -> None:
    sc = dataclasses.replace(SCENARIO.with_overrides(background_rate=50),
                             radio=dataclasses.replace(SCENARIO.radio, range=3.0, loss=0.3))
    world = SimWorld(sc)
    events: list[str] = []
    for _ in range(200):
        world.step()
        events += world.take_events()
    bg = [e for e in events if " bg:" in e]
    ranged = [e for e in bg if e.endswith("(range)")]
    lost = [e for e in bg if e.endswith("(loss)")]
    delivered = [e for e in bg if e.startswith("deliver ")]
    assert ranged and lost and delivered
    # About 30% of the deliveries in range are lost.
    assert 0.2 < len(lost) / (len(lost) + len(delivered)) < 0.4


def test_background_draws_shift_no_other_random_stream() -> None:
    # The team's own message, sent every step through a lossy radio: its
    # losses (the radio's generator) and the GPS noise (the robots') are the
    # same with and without background traffic.
    base = dataclasses.replace(SCENARIO, radio=dataclasses.replace(SCENARIO.radio, loss=0.5))
    base = dataclasses.replace(base, robot_types={
        k: dataclasses.replace(t, gps=dataclasses.replace(t.gps, noise=0.05))
        for k, t in base.robot_types.items()})
    seen = []
    for sc in (base, base.with_overrides(background_rate=50)):
        world = SimWorld(sc)
        mine: list[object] = []
        for k in range(100):
            world.robot("r0").send(Message("heartbeat", "r0", None, {"call": "r0/1"},
                                           sent_at=world.now))
            world.step()
            mine += [e for e in world.take_events() if "r0#" in e]
            mine.append(tuple(r.fix for r in world.robots))
            del k
        seen.append(mine)
    assert seen[0] == seen[1]


def test_focus_cuts_background_traffic_and_focus_off_keeps_it() -> None:
    counts = {}
    for focus in (True, False):
        sc = SCENARIO.with_overrides(background_rate=20, focus=focus)
        s = run_scenario(sc, time_limit=25.0).summary()
        counts[focus] = (s["communications_wm_mean"], s["communications_fm_mean"])
        assert s["background_messages"] > 400 and s["background_rate"] == 20.0
    (wm_on, fm_on), (wm_off, fm_off) = counts[True], counts[False]
    assert wm_on > 150 and wm_off > 150         # the traffic reaches every world model
    # Focus off: the focused map is the model (but for the messages of the
    # last step, which the next focus pass takes in).
    assert fm_off == pytest.approx(wm_off, rel=0.01)
    assert fm_on < 0.8 * wm_on                   # focus on: Communication@EveryWhere, ttl 10


def test_same_seed_same_trace_and_another_seed_another() -> None:
    sc = SCENARIO.with_overrides(background_rate=20)
    a, b = (run_scenario(sc, time_limit=10.0).trace_sha256 for _ in range(2))
    c = run_scenario(sc.with_overrides(seed=2), time_limit=10.0).trace_sha256
    plain = run_scenario(SCENARIO, time_limit=10.0).trace_sha256
    assert a == b and len({a, c, plain}) == 3


def test_both_engines_agree_at_every_step_under_background_traffic() -> None:
    sc = dataclasses.replace(SCENARIO.with_overrides(background_rate=20, radio_retention=5),
                             radio=dataclasses.replace(SCENARIO.radio, range=4.0, loss=0.1,
                                                       retention=5.0))
    (fw, fast), (rw, ref) = (_team(sc, e) for e in ENGINES)
    for k in range(round(8.0 / sc.dt)):
        assert fast.step() == ref.step(), k
        assert fw.take_events() == rw.take_events(), k
        assert fw.snapshot() == rw.snapshot(), k
        for rid in fast.members:
            assert list(fast.members[rid].modeler.view.snapshot().serial()) == list(
                ref.members[rid].modeler.view.snapshot().serial()), (k, rid)
            assert list(fast.members[rid].ctx.focused_map) == list(
                ref.members[rid].ctx.focused_map), (k, rid)


def test_bad_load_overrides_are_one_line_errors(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    db = tmp_path / "r.sqlite"
    for setting, expected in [("background_rate=-1", "background_rate must be a number"),
                              ("radio_retention=0", "radio_retention must be a number"),
                              ("params.help_call_age=soon", "expected a finite number"),
                              ("params.nope=1", "no rule file of the team declares")]:
        argv = ["experiment", str(SCENARIO_PATH), "--team-sizes", "2", "--seeds", "1",
                "--time-limit", "2", "--workers", "1", "--quiet", "--db", str(db),
                "--set", setting]
        try:
            code = main(argv)
        except SystemExit as exc:
            code = int(exc.code or 0)
        err = capsys.readouterr().err
        assert code in (1, 2) and expected in err, (setting, err)
        assert "internal error" not in err and len(err.strip().splitlines()) == 1
        assert not db.exists()


def test_a_sweep_varies_the_age_and_the_load(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    from mapfocus.experiments.store import ResultStore

    db = tmp_path / "r.sqlite"
    argv = ["experiment", str(SCENARIO_PATH), "--team-sizes", "2", "--seeds", "1",
            "--time-limit", "3", "--workers", "1", "--quiet", "--db", str(db),
            "--vary", "params.help_call_age=1,3", "--set", "background_rate=5",
            "--set", "radio_retention=10"]
    assert main(argv) == 0, capsys.readouterr().err
    with ResultStore(db) as store:
        rows = store.rows()
    assert sorted(r["extra"]["params.help_call_age"] for r in rows) == [1.0, 3.0]
    assert all(r["background_rate"] == 5.0 and r["background_messages"] > 0 for r in rows)
