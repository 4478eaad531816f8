"""Faults declared in the scenario (issue 13, "Faults" point 1).

The ``faults:`` section is checked like the rest of a scenario (golden
diagnostics for tests/data/faults); ``--set``/``--vary`` reach every fault
parameter; the simulator plays each kind on both engines alike; the faults
draw from their own stream, so a faulted trace equals the fault-free one up
to the step the first fault starts in; the pictures mark stopped robots.

The runs are the shipped foraging scenario's first seconds (4 robots, seed
1: the first grip at 4.25 s, a call for help, a handshake and heartbeats in
the first 15 s), so each costs about a second.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers import golden_file

from mapfocus.diagnostics import Diagnostics
from mapfocus.lang.faultspec import FaultSpec, check_faults_text
from mapfocus.lang.scenario import RadioSpec, Scenario, check_scenario, load_scenario
from mapfocus.model.messages import Message
from mapfocus.sim.faults import FaultSchedule
from mapfocus.sim.radio import FastRadio, Radio
from mapfocus.sim.run import run_scenario

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT / "tests" / "data" / "faults"
CASES = sorted(p.name for p in CORPUS.glob("*.yaml"))
SCENARIO = load_scenario(ROOT / "scenarios" / "foraging.yaml")
SECONDS = 15.0


def _diagnostics(case: str) -> list[str]:
    sink = Diagnostics()
    check_scenario(CORPUS / case, sink)
    return [d.format().replace(f"{CORPUS}/", "") for d in sink.sorted()]


GOLDEN = golden_file(CORPUS / "expected.txt", [
    "# Expected diagnostics of validating each scenario of tests/data/faults (paths",
    "# relative to that folder); regenerate with",
    "# MAPFOCUS_UPDATE_GOLDEN=1 python -m pytest tests/test_faults.py -k golden",
], CASES, _diagnostics)


def _faulted(text: str, base: Scenario = SCENARIO) -> Scenario:
    sink = Diagnostics()
    faults = check_faults_text(text, sink, roster={r.id: r.type for r in base.robots()})
    assert faults is not None, [d.format() for d in sink.items]
    return dataclasses.replace(base, faults=faults)


def _trace(sc: Scenario, tmp: Path, *, engine: str = "fast",
           seconds: float = SECONDS) -> list[dict[str, Any]]:
    run_scenario(sc, out_dir=tmp, time_limit=seconds, engine=engine)
    return [json.loads(line) for line in (tmp / "trace.jsonl").read_text().splitlines()]


def _events(trace: list[dict[str, Any]]) -> list[tuple[float, str]]:
    return [(r["t"], e) for r in trace if r["type"] == "step" for e in r["events"]]


@pytest.fixture(scope="module")
def fault_free(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, Any]]:
    return _trace(SCENARIO, tmp_path_factory.mktemp("fault-free"))


def _same_prefix(faulted: list[dict[str, Any]], plain: list[dict[str, Any]]) -> int:
    """Assert the traces agree up to the step the first fault starts in (the
    header but for its list of faults); that step's index."""
    header = {k: v for k, v in faulted[0].items() if k != "faults"}
    assert header == plain[0]
    start = next(k for k, r in enumerate(faulted) if r["type"] == "step" and any(
        e.startswith("fault start") for e in r["events"]))
    assert faulted[1:start] == plain[1:start]
    return start


# -- the language ---------------------------------------------------------------------------
@pytest.mark.parametrize("case", CASES)
def test_golden_diagnostics_of_wrong_faults(case: str) -> None:
    assert _diagnostics(case) == GOLDEN()[case]


def test_every_problem_is_reported_at_once() -> None:
    assert len(GOLDEN()["kinds.yaml"]) == 8


def test_the_example_scenario_validates_with_its_faults() -> None:
    sc = load_scenario(ROOT / "scenarios" / "foraging-faults.yaml")
    assert [(f.name, f.kind) for f in sc.faults] == [("cut", "partition"),
                                                      ("leader_down", "stop")]
    down = sc.faults[1]
    assert down.trigger is not None and (down.trigger.event, down.trigger.role,
                                         down.trigger.delay) == ("grip", "leader", 5.0)
    assert (sc.faults[0].start, sc.faults[0].duration, sc.faults[0].halves) == (120.0, 60.0,
                                                                                True)


def test_to_becomes_a_duration() -> None:
    sc = _faulted("x: {kind: blind, robots: [r0], sensor: camera, from: 2, to: 4.5}")
    assert (sc.faults[0].start, sc.faults[0].duration) == (2.0, 2.5)


# -- --set / --vary --------------------------------------------------------------------------
def test_overrides_reach_fault_parameters_and_check_them_again() -> None:
    sc = load_scenario(ROOT / "scenarios" / "foraging-faults.yaml")
    changed = sc.with_overrides(faults={"cut": {"for": 30.0, "from": 10},
                                        "leader_down": {"after": {"delay": 0.5},
                                                        "keep_grip": True}})
    cut, down = changed.faults
    assert (cut.start, cut.duration) == (10.0, 30.0)
    assert down.trigger is not None and down.trigger.delay == 0.5 and down.keep_grip
    assert sc.faults[0].duration == 60.0  # the original is untouched
    with pytest.raises(ValueError, match=r"no fault 'cutt'.*did you mean 'cut'"):
        sc.with_overrides(faults={"cutt": {"for": 3.0}})
    with pytest.raises(ValueError, match="'forr' is not a fault parameter; did you mean 'for'"):
        sc.with_overrides(faults={"cut": {"forr": 3.0}})
    with pytest.raises(ValueError, match=r"faults.cut.for=-3.0: expected a finite number > 0"):
        sc.with_overrides(faults={"cut": {"for": -3.0}})
    with pytest.raises(ValueError, match=r"keep_grip.*does not apply to a partition"):
        sc.with_overrides(faults={"cut": {"keep_grip": True}})
    with pytest.raises(ValueError, match="no rule file of the team has a role 'ledaer'"):
        sc.with_overrides(faults={"leader_down": {"after": {"role": "ledaer"}}})
    assert sc.with_overrides(faults={"leader_down": {"after": {"role": "supporter"}}}
                             ).faults[1].trigger == dataclasses.replace(
        sc.faults[1].trigger, role="supporter")  # type: ignore[type-var]


def test_a_smaller_team_must_still_hold_the_robots_a_fault_names() -> None:
    sc = _faulted("x: {kind: stop, robots: [r3], at: 1}")
    with pytest.raises(ValueError, match=r"fault 'x' names robot\(s\) r3, not in the team of 2"):
        sc.with_overrides(robots=2)


def test_a_sweep_plans_and_applies_fault_overrides() -> None:
    from mapfocus.experiments.bundle import bundle_scenario
    from mapfocus.experiments.sweep import _apply, plan

    bundle = bundle_scenario(ROOT / "scenarios" / "foraging-faults.yaml")
    tasks = plan(bundle, team_sizes=[4], seeds=[1], extra={"faults.cut.for": 20},
                 vary={"faults.leader_down.after.delay": [1, 2]})
    scenarios = [_apply(load_scenario(ROOT / "scenarios" / "foraging-faults.yaml"), t.params)
                 for t in tasks]
    assert [(s.faults[0].duration, s.faults[1].trigger.delay)  # type: ignore[union-attr]
            for s in scenarios] == [(20.0, 1.0), (20.0, 2.0)]
    with pytest.raises(ValueError, match="no fault 'nope'"):
        plan(bundle, team_sizes=[4], seeds=[1], extra={"faults.nope.at": 3})


def test_the_cli_refuses_an_override_of_a_fault_that_does_not_exist(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from mapfocus.cli import main

    rc = main(["experiment", str(ROOT / "scenarios" / "foraging-faults.yaml"), "--seeds", "1",
               "--team-sizes", "4", "--set", "faults.nope.at=3", "--db",
               str(tmp_path / "r.sqlite"), "--quiet", "--workers", "1"])
    assert rc == 2
    assert "no fault 'nope' (faults: cut, leader_down)" in capsys.readouterr().err


# -- the schedule and the radio, without a simulation ---------------------------------------
def test_any_is_drawn_from_the_faults_own_stream() -> None:
    spec = FaultSpec("x", "stop", start=1.0, any=2)
    picks = {FaultSchedule((spec,), ["r0", "r1", "r2", "r3"], dt=0.05, seed=s).faults[0].robots
             for s in range(8)}
    assert len(picks) > 1 and all(len(p) == 2 for p in picks)
    again = FaultSchedule((spec,), ["r0", "r1", "r2", "r3"], dt=0.05, seed=3).faults[0].robots
    assert again == FaultSchedule((spec,), ["r3", "r1", "r0", "r2"], dt=0.05,
                                  seed=3).faults[0].robots


def _radio(cls: type[Radio], fault: FaultSpec) -> tuple[list[str], list[tuple[int, str, str]]]:
    """Ten broadcasts r0 -> r1, r2 under ``fault``: the events and (tick, receiver, key)."""
    schedule = FaultSchedule((fault,), ["r0", "r1", "r2"], dt=0.05, seed=1)
    schedule.update(0, {}, [])
    radio = cls(RadioSpec(latency=0.05, range=50.0), dt=0.05, rng=np.random.default_rng(0))
    radio.links = schedule.link
    where = {"r0": (0.0, 0.0), "r1": (1.0, 0.0), "r2": (2.0, 0.0)}
    events, arrived = [], []
    for tick in range(1, 60):
        if tick <= 10:
            radio.submit(Message("hello", "r0", None, sent_at=tick * 0.05, seq=tick))
        events += radio.transmit(tick, where)
        arrived += [(tick, r, m.key) for r, m in radio.due(tick)]
    return events, arrived


@pytest.mark.parametrize("cls", [Radio, FastRadio])
def test_link_faults_lose_delay_duplicate_and_reorder(cls: type[Radio]) -> None:
    _, plain = _radio(cls, FaultSpec("l", "link", start=0.0, delay=0.0, receivers=("r2",)))
    assert [t for t, _, _ in plain] == [t for t in range(2, 12) for _ in range(2)]
    events, got = _radio(cls, FaultSpec("l", "link", start=0.0, loss=0.5, receivers=("r2",)))
    lost = [e for e in events if e.endswith("(fault l)")]
    assert lost and all("-> r2" in e for e in lost)
    assert len([a for a in got if a[1] == "r1"]) == 10  # r0 -> r1 is not the faulted link
    _, got = _radio(cls, FaultSpec("l", "link", start=0.0, delay=0.5))
    assert [t for t, _, _ in got][:2] == [12, 12]  # 10 steps late
    events, got = _radio(cls, FaultSpec("l", "link", start=0.0, duplicate=1.0))
    assert len(got) == 40 and sum(e.startswith("duplicate") for e in events) == 20
    _, got = _radio(cls, FaultSpec("l", "link", start=0.0, reorder=0.5, window=0.5))
    order = [int(k.split("#")[1]) for _, r, k in got if r == "r1"]
    assert sorted(order) == list(range(1, 11)) and order != sorted(order)


def test_both_radios_draw_the_same_link_faults() -> None:
    fault = FaultSpec("l", "link", start=0.0, loss=0.3, duplicate=0.3, reorder=0.3)
    assert _radio(Radio, fault) == _radio(FastRadio, fault)


# -- the simulator ----------------------------------------------------------------------------
def test_a_stopped_leader_drops_its_item_and_neither_moves_nor_sends_nor_thinks(
        tmp_path: Path, fault_free: list[dict[str, Any]]) -> None:
    sc = _faulted("down: {kind: stop, after: {event: grip, role: leader, delay: 1}}")
    trace = _trace(sc, tmp_path)
    start = _same_prefix(trace, fault_free)
    events = [e for _, e in _events(trace)]
    assert "fault start down stop r3" in events and "release r3 i0 (stopped)" in events
    steps = [r for r in trace if r["type"] == "step"][start - 1:]
    poses = {tuple(row[1:3]) for r in steps for row in r["robots"] if row[0] == "r3"}
    assert len(poses) == 1  # zero velocity every step
    assert all(r.get("stopped") == ["r3"] for r in steps)
    after = [e for r in steps for e in r["events"]]
    assert not any(e.startswith("send r3#") for e in after)
    t0 = steps[0]["t"]
    assert not any(r["type"] == "decision" and r["robot"] == "r3" and r["t"] > t0
                   for r in trace)
    item = [[it for it in r["items"] if it[0] == "i0"] for r in steps[:3]]
    assert item[0][0][3] is None  # dropped: nobody holds it


def test_keep_grip_keeps_the_item(tmp_path: Path) -> None:
    sc = _faulted("down: {kind: stop, robots: [r3], from: 6, for: 3, keep_grip: true}")
    trace = _trace(sc, tmp_path, seconds=10.0)
    events = [e for _, e in _events(trace)]
    assert "fault start down stop r3" in events and "fault end down" in events
    assert not any("(stopped)" in e and e.startswith("release") for e in events)
    during = [r for r in trace if r["type"] == "step" and 6.0 <= r["t"] < 9.0]
    assert all([row[0], row[4]] == ["r3", "i0"] for r in during for row in r["robots"]
               if row[0] == "r3")
    sends = [t for t, e in _events(trace) if e.startswith("send r3#")]
    assert not [t for t in sends if 6.0 <= t < 9.0]
    assert [t for t in sends if t >= 9.0]  # once the interval ends, it acts again


def test_silence_blind_and_partition(tmp_path: Path, fault_free: list[dict[str, Any]]) -> None:
    sc = _faulted("""
mute: {kind: silence, robots: [r3], radio: send, from: 4.3, for: 3}
deaf: {kind: silence, robots: [r0], radio: receive, from: 4.3, for: 3}
eyes: {kind: blind, robots: [r1], sensor: camera, from: 4.3, for: 5}
cut: {kind: partition, groups: [[r0, r1]], from: 9, for: 4}
""")
    trace = _trace(sc, tmp_path)
    _same_prefix(trace, fault_free)
    events = _events(trace)
    muted = [e for t, e in events if e.startswith("lose r3#") and e.endswith("(fault mute)")]
    assert muted and not any(e.startswith("send r3#") for t, e in events if 4.3 <= t < 7.3)
    assert any(e.endswith("-> r0 (fault deaf)") for _, e in events)
    assert any(e.endswith("(fault cut)") for t, e in events if 9.0 <= t < 13.0)
    assert "fault start cut partition r0,r1|r2,r3" in [e for _, e in events]
    # the blind camera adds nothing to r1's world model; the fault-free one does
    def sizes(tr: list[dict[str, Any]]) -> list[int]:
        return [row[6] for r in tr if r["type"] == "step" and 4.5 <= r["t"] < 9.0
                for row in r["robots"] if row[0] == "r1"]
    assert sizes(trace) != sizes(fault_free)


def test_a_link_fault_in_a_run(tmp_path: Path, fault_free: list[dict[str, Any]]) -> None:
    sc = _faulted("bad: {kind: link, senders: [r3], loss: 0.5, duplicate: 0.5, delay: 0.2, "
                  "at: 4}")
    trace = _trace(sc, tmp_path)
    _same_prefix(trace, fault_free)
    events = [e for _, e in _events(trace)]
    assert any(e.endswith("(fault bad)") for e in events)
    assert any(e.startswith("duplicate r3#") for e in events)


ALL_KINDS = """
a_stop: {kind: stop, any: 1, from: 5, for: 4}
b_mute: {kind: silence, robots: [r2], from: 4, for: 3}
c_blind: {kind: blind, robots: [r1], sensor: range, from: 3, for: 6}
d_gps: {kind: blind, robots: [r0], sensor: gps, from: 6, for: 3}
e_link: {kind: link, loss: 0.3, duplicate: 0.3, reorder: 0.3, delay: 0.1, from: 4}
f_cut: {kind: partition, halves: true, from: 10, for: 3}
g_next: {kind: stop, after: {event: start, role: supporter, count: 2, delay: 0.5}, for: 3}
"""


@pytest.mark.slow
def test_both_engines_give_one_trace_for_every_fault_kind(tmp_path: Path) -> None:
    sc = _faulted(ALL_KINDS)
    fast = _trace(sc, tmp_path / "fast")
    ref = _trace(sc, tmp_path / "reference", engine="reference")
    plain = _trace(SCENARIO, tmp_path / "plain", engine="reference")
    assert fast[:-1] == ref[:-1]  # all but the summary (its wall time)
    _same_prefix(ref, plain)  # the reference's own fault-free run, up to the first fault
    started = {e.split()[2] for _, e in _events(fast) if e.startswith("fault start")}
    assert started == {"a_stop", "b_mute", "c_blind", "d_gps", "e_link", "f_cut", "g_next"}


def test_the_shipped_scenario_has_no_faults_and_no_fault_keys(
        fault_free: list[dict[str, Any]]) -> None:
    assert SCENARIO.faults == ()
    assert "faults" not in fault_free[0]
    assert not any("stopped" in r for r in fault_free)


# -- pictures ---------------------------------------------------------------------------------
def test_stopped_robots_are_grey_with_an_x(tmp_path: Path) -> None:
    from mapfocus.viz.arena import _Arena, frame_at, read_trace

    sc = _faulted("down: {kind: stop, robots: [r2], at: 1}")
    _trace(sc, tmp_path, seconds=2.0)
    trace = read_trace(tmp_path / "trace.jsonl")
    frame = frame_at(trace, 1.5)
    assert frame.stopped == ("r2",)
    arena = _Arena(trace.header, 50)
    arena.update(frame)
    assert arena.robots["r2"].get_gid() == "robot:r2:stopped"
    assert arena.robots["r1"].get_gid() == "robot:r1"
    assert list(arena.stopped.get_xdata()) == [r.x for r in frame.robots if r.id == "r2"]


def test_a_header_without_a_focus_strength_still_draws(tmp_path: Path) -> None:
    # Regression: a scenario with no focus.strength wrote "strength": null in the
    # header, and the pictures refused the trace ("must be a finite number").
    from mapfocus.viz.arena import read_trace

    sc = dataclasses.replace(SCENARIO.with_overrides(robots=2, items=1),
                             focus=dataclasses.replace(SCENARIO.focus, strength=None))
    run_scenario(sc, out_dir=tmp_path, time_limit=0.5)
    assert read_trace(tmp_path / "trace.jsonl").header.focus_strength == 1.0


def test_all_strikes_every_robot_whatever_the_team_size() -> None:
    """``all: true`` strikes the whole team a sweep gives; with ``robots`` or
    ``any`` it is an error, and ``all: false`` strikes nobody (an error)."""
    from mapfocus.diagnostics import Diagnostics
    from mapfocus.lang.faultspec import check_faults_text
    from mapfocus.sim.faults import FaultSchedule

    roster = {f"r{k}": "bot" for k in range(6)}
    faults = check_faults_text("b: {kind: blind, sensor: camera, all: true, from: 1, for: 1}",
                               Diagnostics(), roster=roster)
    assert faults is not None and faults[0].every
    schedule = FaultSchedule(faults, list(roster), dt=0.05, seed=1)
    assert schedule.faults[0].robots == tuple(sorted(roster))
    for text, message in (("b: {kind: stop, all: true, any: 2, at: 1}", "not any and all"),
                          ("b: {kind: stop, all: false, at: 1}", "strikes nobody")):
        sink = Diagnostics()
        assert check_faults_text(text, sink, roster=roster) is None
        assert any(message in d.message for d in sink.items), [d.format() for d in sink.items]


def test_idle_at_end_tells_a_stall_from_a_team_still_acting() -> None:
    """``idle_at_end_s`` (the run summary): near 0 when robots act to the end;
    the time since the stop when every robot is stopped (nobody acts)."""
    base = SCENARIO.with_overrides(robots=2)
    acting = run_scenario(base, time_limit=20.0).summary()
    assert acting["timed_out"] and acting["idle_at_end_s"] < 1.0
    stalled = run_scenario(_faulted("all_down: {kind: stop, all: true, at: 5}", base),
                           time_limit=20.0).summary()
    assert stalled["idle_at_end_s"] == pytest.approx(15.0, abs=0.11)


# The supporter's (or leader's) patience in the shipped foraging behaviours
# (behaviours/foraging.yaml): ``mate_lost`` seconds of silence from the
# partner end the cooperation; partners send a heartbeat every ``heartbeat``
# seconds, so the silence began up to that long before the fault.
MATE_LOST, HEARTBEAT = 5.0, 1.25


@pytest.mark.parametrize("name", ["leader-stopped", "supporter-stopped"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_partner_of_a_stopped_robot_gives_it_up_within_its_timeout(
        tmp_path: Path, name: str, seed: int) -> None:
    """Issue 13 point 2: the partner of a robot stopped mid-carry gives it up
    once it has been silent ``mate_lost`` seconds (counted from its last
    heartbeat, so up to a heartbeat before the fault; a tick or two late at
    most), and goes on: a supporter returns to searching, a leader still
    holding its item calls for help again. The run summary records the
    release (``partner_release``), which ``mapfocus robustness`` counts."""
    sc = dataclasses.replace(load_scenario(ROOT / "scenarios" / "faults" / f"{name}.yaml"),
                             seed=seed)
    # These seeds' faults start at 7-15 s and the partner lets go 4-5 s later:
    # 25 s hold the release and what follows it.
    result = run_scenario(sc, out_dir=tmp_path, time_limit=25.0)
    trace = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text().splitlines()]
    records = result.summary()["partner_release"]
    assert records, "the fault found nobody's partner to stop"
    for rec in records:
        assert MATE_LOST - HEARTBEAT <= rec["after_s"] <= MATE_LOST + 0.25, rec
        back, who = rec["at_s"] + rec["after_s"], rec["partner"]
        if name == "leader-stopped":
            decided = [r["state"] for r in trace if r["type"] == "decision"
                       and r["robot"] == who and abs(r["t"] - back) <= 0.15]
            assert "searching" in decided, (rec, decided)
        else:
            calls = [r["t"] for r in trace if r["type"] == "step" and back <= r["t"] <= back + 2
                     for e in r["events"] if e.startswith(f"send {who}#") and "help_call" in e]
            assert calls, rec


def test_a_fault_free_run_records_no_partner_release(tmp_path: Path) -> None:
    assert run_scenario(SCENARIO, time_limit=20.0).summary()["partner_release"] == []
