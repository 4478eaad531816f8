"""The per-robot state log (mapfocus.sim.statelog, issue 15 point 0).

``run --out DIR`` writes ``DIR/state.jsonl.gz``; ``load_state(DIR).at(robot, t)``
must give back, at any step, what the live robot held then (its world model
and focused map as :func:`~mapfocus.sim.run.focus_snapshot` shows them,
rounded as the log rounds, and its tree's node statuses), and the trace and
its SHA-256 must not change because the log is written.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path
from typing import Any

import pytest

from mapfocus.cli import main
from mapfocus.lang.scenario import load_scenario
from mapfocus.robot.team import Team
from mapfocus.sim.monitor import robot_tree
from mapfocus.sim.run import focus_snapshot, run_scenario
from mapfocus.sim.statelog import (
    _CODES,
    STATE_FILE,
    StateLogError,
    StateLogger,
    load_state,
)

ROOT = Path(__file__).resolve().parents[1]
FORAGING = str(ROOT / "scenarios" / "foraging.yaml")
FAULTS = str(ROOT / "scenarios" / "foraging-faults.yaml")


def _rounded(v: Any) -> Any:
    """The test's own rounding of focus_snapshot's values (1 mm, 1e-3)."""
    if isinstance(v, float):
        return round(v, 3) if math.isfinite(v) else str(v)
    if isinstance(v, dict):
        return {k: _rounded(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_rounded(x) for x in v]
    return v


class _Sampler:
    """An observer that keeps, at every ``every``-th step, each robot's live
    state: focus_snapshot and the BT.CPP status of every uid."""

    def __init__(self, every: int) -> None:
        self.every, self.n = every, 0
        self.samples: list[tuple[float, str, dict[str, Any], dict[int, int]]] = []
        self.team: Team[Any] | None = None
        self.trees: dict[str, Any] = {}

    def start(self, team: Team[Any], rules: dict[str, Any]) -> None:
        self.team = team
        self.trees = {rid: robot_tree(m, rules[rid]) for rid, m in team.members.items()}

    def step(self, t: float) -> None:
        self.n += 1
        if self.n % self.every:
            return
        assert self.team is not None
        for rid in self.team.members:
            statuses = {uid: _CODES[node.status] for uid, node in self.trees[rid].nodes}
            self.samples.append((t, rid, focus_snapshot(self.team, rid), statuses))

    def close(self) -> None:
        pass


@pytest.fixture(scope="module")
def logged(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, _Sampler, str]:
    """A 30 s faulty run (a robot stops) logged with 5 s keyframes, sampled every 37 steps."""
    out = tmp_path_factory.mktemp("statelog")
    sc = load_scenario(FAULTS).with_overrides(robots=4)
    sampler = _Sampler(37)
    result = run_scenario(sc, time_limit=30.0,
                          observers=[StateLogger(out, keyframe_every=5.0), sampler])
    return out, sampler, result.trace_sha256


def test_at_gives_back_the_live_state(logged: tuple[Path, _Sampler, str]) -> None:
    out, sampler, _ = logged
    log = load_state(out)
    assert len(sampler.samples) > 40
    for t, rid, snap, statuses in sampler.samples:
        view = log.at(rid, t)
        assert view.world_model == _rounded(snap["world_model"]), (rid, t)
        assert view.focused_map == _rounded(snap["focused_map"]), (rid, t)
        assert view.statuses == statuses, (rid, t)
    assert any(s[2]["focused_map"] for s in sampler.samples)  # not a vacuous check
    assert any(1 in s[3].values() for s in sampler.samples)  # something RUNNING


def test_seeking_back_and_forth_equals_replaying_in_order(
        logged: tuple[Path, _Sampler, str]) -> None:
    out, sampler, _ = logged
    forward = load_state(out)
    times = sorted({s[0] for s in sampler.samples})
    expected = {(rid, t): forward.at(rid, t) for t in times for rid in forward.robots}
    jumping = load_state(out)  # a fresh reader, asked in a scrambled order
    for t in times[::-3] + times[1::2] + times[::5]:
        for rid in reversed(jumping.robots):
            assert jumping.at(rid, t) == expected[(rid, t)], (rid, t)


def test_the_file_holds_keyframes_trees_and_deltas(logged: tuple[Path, _Sampler, str]) -> None:
    out, _, _ = logged
    with gzip.open(out / STATE_FILE, "rt") as f:
        lines = [json.loads(x) for x in f]
    header, records = lines[0], lines[1:]
    assert header["format"] == "mapfocus-state" and header["version"] == 1
    assert set(header["robots"]) == {"r0", "r1", "r2", "r3"}
    for tree in header["robots"].values():
        assert tree["xml"].startswith("<root") and f'_uid="{tree["uids"][0]}"' in tree["xml"]
    keys = [r["t"] for r in records if r["type"] == "key"]
    assert keys[:2] == [0.0, 5.0] and len(keys) == 6  # 0, 5, ..., 25 s
    assert records[-1] == {"type": "end", "t": 29.95}
    deltas = [r for r in records if r["type"] == "delta"]
    assert any("st" in p for r in deltas for p in r["robots"].values())
    assert any("del" in p.get("wm", {}) for r in deltas for p in r["robots"].values())
    log = load_state(out)
    assert log.start == 0.0 and log.end == 29.95 and log.robots == ["r0", "r1", "r2", "r3"]


def test_the_gzip_bytes_are_the_same_for_the_same_run(tmp_path: Path) -> None:
    sc = load_scenario(FORAGING).with_overrides(robots=2, items=2)
    for name in ("a", "b"):
        run_scenario(sc, time_limit=3.0, observers=[StateLogger(tmp_path / name)])
    a, b = ((tmp_path / n / STATE_FILE).read_bytes() for n in "ab")
    assert a == b and a[:2] == b"\x1f\x8b"


def test_the_trace_and_its_sha_do_not_change(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["run", FORAGING, "--robots", "3", "--time-limit", "8", "--json", "--quiet"]
    assert main(argv) == 0
    bare = json.loads(capsys.readouterr().out)
    assert main([*argv, "--out", str(tmp_path / "out")]) == 0
    logged = json.loads(capsys.readouterr().out)
    assert logged["trace_sha256"] == bare["trace_sha256"]
    assert (tmp_path / "out" / STATE_FILE).stat().st_size > 1000
    assert load_state(tmp_path / "out").end == 7.95


def test_status_codes_are_groot2s_and_btcpps() -> None:
    """The state log writes the one py_trees -> BT.CPP table (mapfocus.bt.status,
    shared with the Groot2 monitor), and its codes are BehaviorTree.CPP's own
    NodeStatus values (read from the real engine, not restated here)."""
    import behaviortreepy as bt

    from mapfocus.bt.groot2 import STATUS_CODES
    from mapfocus.bt.status import BTCPP_NAMES

    assert dict(_CODES) == dict(STATUS_CODES)
    assert {name: code for code, name in BTCPP_NAMES.items()} == {
        name: int(getattr(bt.NodeStatus, name).value) for name in BTCPP_NAMES.values()}
    assert {s.name: BTCPP_NAMES[c] for s, c in _CODES.items()} == {
        "INVALID": "IDLE", "RUNNING": "RUNNING", "SUCCESS": "SUCCESS", "FAILURE": "FAILURE"}


def test_a_cut_gzip_file_reads_its_whole_lines(logged: tuple[Path, _Sampler, str],
                                               tmp_path: Path) -> None:
    out, _, _ = logged
    data = (out / STATE_FILE).read_bytes()
    (tmp_path / STATE_FILE).write_bytes(data[: len(data) * 2 // 3])
    cut = load_state(tmp_path)
    whole = load_state(out)
    assert 0 < len(cut.records) < len(whole.records)
    assert cut.records == whole.records[: len(cut.records)]
    t = cut.end
    assert cut.at("r1", t) == whole.at("r1", t)


@pytest.mark.parametrize(("content", "message"), [
    (None, "no state log"),
    (b"", "not a mapfocus state log"),
    (b"{not json\n", ":1: not a JSON line"),
    (b'{"type": "key", "t": 0}\n', ":1: not a state-log record (the first line must be"),
    (b'{"type": "header", "format": "other"}\n', "not a mapfocus state log"),
    (b'{"type": "header", "format": "mapfocus-state", "version": 9}\n', "version 9"),
    (b'{"type": "header", "format": "mapfocus-state", "version": 1, "robots": {}}\n',
     "no keyframe"),
    (b"\x1f\x8b\x08garbage", "cannot read the state log"),
    (b"\xff\xfe", "cannot read the state log"),
])
def test_a_bad_file_is_one_named_error(tmp_path: Path, content: bytes | None,
                                       message: str) -> None:
    if content is not None:
        (tmp_path / STATE_FILE).write_bytes(content)
    with pytest.raises(StateLogError) as err:
        load_state(tmp_path)
    assert message in str(err.value) and str(tmp_path) in str(err.value)
    assert "\n" not in str(err.value)


def test_an_unknown_robot_is_a_named_error(logged: tuple[Path, _Sampler, str]) -> None:
    with pytest.raises(StateLogError, match=r"no robot 'r9'.*robots: r0, r1, r2, r3"):
        load_state(logged[0]).at("r9", 1.0)


def test_both_engines_write_the_same_state_log(tmp_path: Path) -> None:
    """The fast and the reference engine hold the same maps and statuses."""
    sc = load_scenario(FAULTS).with_overrides(robots=3)
    for engine in ("fast", "reference"):
        run_scenario(sc, time_limit=4.0, engine=engine,
                     observers=[StateLogger(tmp_path / engine, keyframe_every=1.0)])
    fast, reference = ((tmp_path / e / STATE_FILE).read_bytes() for e in ("fast", "reference"))
    assert fast == reference and len(fast) > 1000


def test_a_folder_in_the_way_of_the_state_log_is_refused_before_the_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "out" / STATE_FILE).mkdir(parents=True)
    assert main(["run", FORAGING, "--time-limit", "1", "--quiet",
                 "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{STATE_FILE}' is a folder: the run writes its {STATE_FILE} there" in err
    assert not (tmp_path / "out" / "trace.jsonl").exists()  # refused before the run
