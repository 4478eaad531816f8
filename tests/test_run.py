"""``mapfocus run``: summaries, traces and determinism of whole simulated runs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from mapfocus.cli import main
from mapfocus.lang.scenario import load_scenario, load_scenario_text
from mapfocus.sim.run import run_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "foraging.yaml"
RULES = ROOT / "rules" / "foraging.yaml"
FIELDS = {"scenario", "seed", "robots", "focus", "pucks", "delivered", "first_delivery_s",
          "completion_s", "sim_time_s", "wall_s", "timed_out", "messages",
          "behaviour_switches", "violations", "trace_sha256"}


def members_scenario(order: list[str]) -> str:
    where = {"a1": (2.0, 8.0), "b2": (3.0, 8.0), "c3": (8.0, 3.0)}
    members = "\n".join(f"    - {{id: {rid}, type: forager, position: [{where[rid][0]}, "
                        f"{where[rid][1]}], heading: 0.5}}" for rid in order)
    return f"""version: 1
kind: scenario
name: members
rules: {RULES}
seed: 5
time_limit: 20
arena: {{size: [10, 10], home: {{corner: sw, size: 2.0}}}}
items: {{count: 4}}
robot_types:
  forager: {{}}
team:
  members:
{members}
"""


def test_summary_has_every_field_and_the_trace_explains_each_decision(tmp_path: Path) -> None:
    sc = load_scenario(SCENARIO).with_overrides(robots=3, items=3)
    result = run_scenario(sc, out_dir=tmp_path, time_limit=12.0)
    s = result.summary()
    assert set(s) >= FIELDS
    assert (s["robots"], s["pucks"], s["focus"], s["sim_time_s"]) == (3, 3, "on", 12.0)
    assert s["timed_out"] is True and s["completion_s"] is None
    lines = (tmp_path / "trace.jsonl").read_text().splitlines()
    records = [json.loads(line) for line in lines]
    assert records[0]["type"] == "header" and records[-1]["type"] == "summary"
    assert records[-1]["trace_sha256"] == s["trace_sha256"]
    steps = [r for r in records if r["type"] == "step"]
    assert len(steps) == s["steps"] == 240
    assert {len(row) for st in steps for row in st["robots"]} == {8}
    decisions = [r for r in records if r["type"] == "decision"]
    assert {d["robot"] for d in decisions} == {"r0", "r1", "r2"}
    for d in decisions:
        assert {"state", "behaviour", "role", "rule", "fired", "conditions"} <= set(d)
    # The behaviour recorded per step is the one the last decision chose.
    last: dict[str, str] = {}
    for r in records[1:-1]:
        if r["type"] == "decision":
            role = f"@{r['role']}" if r["role"] else ""
            last[r["robot"]] = (r["behaviour"] or "") + role
        else:
            for row in r["robots"]:
                assert row[5] == last[row[0]]
    import hashlib
    h = hashlib.sha256()
    for line in lines[:-1]:
        h.update(line.encode() + b"\n")
    assert h.hexdigest() == s["trace_sha256"]
    snap = json.loads((tmp_path / "focus.json").read_text())
    assert snap["robot"] == "r0" and len(snap["focused_map"]) <= len(snap["world_model"])


def test_same_seed_same_trace_other_seed_other_trace() -> None:
    sc = load_scenario(SCENARIO).with_overrides(robots=2, items=2)
    a = run_scenario(sc, time_limit=8.0).trace_sha256
    assert run_scenario(sc, time_limit=8.0).trace_sha256 == a
    assert run_scenario(sc.with_overrides(seed=2), time_limit=8.0).trace_sha256 != a


def test_reordering_robots_in_the_file_changes_nothing(tmp_path: Path) -> None:
    shas = []
    for order in (["a1", "b2", "c3"], ["c3", "a1", "b2"]):
        sc = load_scenario_text(members_scenario(order), str(tmp_path / "s.yaml"))
        shas.append(run_scenario(sc, time_limit=10.0).trace_sha256)
    assert shas[0] == shas[1]


@pytest.mark.slow
def test_bit_identical_across_processes_and_hash_seeds() -> None:
    shas = set()
    for hash_seed in ("0", "1", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        out = subprocess.run(
            [sys.executable, "-m", "mapfocus.cli", "run", str(SCENARIO), "--robots", "3",
             "--items", "3", "--time-limit", "10", "--json", "--quiet"],
            capture_output=True, text=True, env=env, cwd=ROOT, check=True)
        shas.add(json.loads(out.stdout)["trace_sha256"])
    assert len(shas) == 1


def test_focus_off_and_strength_reach_the_robots() -> None:
    sc = load_scenario(SCENARIO).with_overrides(robots=2, items=2, focus=False)
    s = run_scenario(sc, time_limit=5.0).summary()
    assert s["focus"] == "off"
    on = run_scenario(sc.with_overrides(focus=True, strength=0.5), time_limit=5.0).summary()
    assert on["focus"] == "on" and on["strength"] == 0.5


def test_cli_json_prints_one_object(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", str(SCENARIO), "--robots", "2", "--items", "1", "--time-limit", "3",
                 "--json", "--quiet"])
    assert code == 0
    s = json.loads(capsys.readouterr().out)
    assert set(s) >= FIELDS and s["robots"] == 2


def test_cli_text_summary_and_pictures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", str(SCENARIO), "--robots", "2", "--items", "2", "--time-limit", "3",
                 "--out", str(tmp_path), "--animate", "gif", "--quiet"])
    assert code == 0
    out = capsys.readouterr().out
    assert "delivered" in out and "trace sha256" in out
    for name in ("trace.jsonl", "focus.json", "arena.png", "focus.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert list(tmp_path.glob("*.gif"))


def test_cli_bad_scenario_is_located_and_exits_1(tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(members_scenario(["a1"]).replace("time_limit: 20", "time_limit: -3"))
    assert main(["run", str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:6:" in err and "Traceback" not in err


def test_cli_robots_on_a_member_list_is_a_usage_error(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "m.yaml"
    f.write_text(members_scenario(["a1", "b2"]))
    assert main(["run", str(f), "--robots", "5"]) == 2
    assert "explicit member list" in capsys.readouterr().err
