"""MCAP files for Foxglove: ``run --mcap`` and ``mapfocus mcap`` (issue 15, points 1-2).

The file is read back twice, by two independent readers -- the ``mcap``
Python reader and the TypeScript ``@mcap/core`` under node
(``tools/mcap-node/count.mjs``) -- which must count the same messages per
channel (the issue's first acceptance line); every message of a Foxglove
schema is validated against that schema's JSON Schema as published in
``@foxglove/schemas`` (vendored in ``mapfocus/data/foxglove/``), every message of
mapfocus's own channels against ``schemas/mapfocus/``. The converter of an
``--out`` folder writes the very bytes the run wrote, and two processes
running the same seed write the same bytes.
"""

from __future__ import annotations

import itertools
import json
import math
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from mapfocus.cli import main
from mapfocus.sim.mcaplog import (
    FOXGLOVE_SCHEMAS,
    MAP_PERIOD,
    OWN_SCHEMAS,
    McapError,
    convert,
    message_counts,
    read_messages,
)
from mapfocus.sim.statelog import STATE_FILE, load_state

ROOT = Path(__file__).resolve().parents[1]
FORAGING = str(ROOT / "scenarios" / "foraging.yaml")
FAULTS = str(ROOT / "scenarios" / "foraging-faults.yaml")
NODE_READER = ROOT / "tools" / "mcap-node" / "count.mjs"

Messages = list[tuple[str, str, int, dict[str, Any]]]


@pytest.fixture(scope="module")
def accepted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Messages]:
    """The acceptance run: ``run scenarios/foraging.yaml --time-limit 60 --mcap run.mcap``
    (with ``--out`` too, for the converter and the state log)."""
    tmp = tmp_path_factory.mktemp("mcap")
    mcap, out = tmp / "run.mcap", tmp / "out"
    assert main(["run", FORAGING, "--time-limit", "60", "--mcap", str(mcap), "--out", str(out),
                 "--quiet", "--json"]) == 0
    return mcap, out, list(read_messages(mcap))


@pytest.fixture(scope="module")
def faulty(tmp_path_factory: pytest.TempPathFactory) -> Messages:
    """A run in which the first leader stops (foraging-faults.yaml: at 9.35 s), 12 s."""
    mcap = tmp_path_factory.mktemp("mcap-faults") / "faults.mcap"
    assert main(["run", FAULTS, "--time-limit", "12", "--mcap", str(mcap), "--quiet",
                 "--json"]) == 0
    return list(read_messages(mcap))


def _node_counts(path: Path) -> dict[str, int]:
    if shutil.which("node") is None or not (NODE_READER.parent / "node_modules").is_dir():
        pytest.fail("node and tools/mcap-node/node_modules are needed: run tools/test-deps.sh")
    done = subprocess.run(["node", str(NODE_READER), str(path)], capture_output=True,
                          text=True, timeout=60, check=False)
    assert done.returncode == 0, done.stderr
    counts: dict[str, int] = json.loads(done.stdout)
    return counts


# -- the two readers ----------------------------------------------------------------------
@pytest.mark.slow  # starts node
def test_acceptance_both_readers_count_the_same_messages_per_channel(
        accepted: tuple[Path, Path, Messages]) -> None:
    mcap, _, messages = accepted
    python = message_counts(mcap)
    assert python == dict(sorted(Counter(m[0] for m in messages).items()))
    assert _node_counts(mcap) == python
    robots = [f"r{k}" for k in range(4)]
    expected = {"/arena", "/scene", "/items", "/tf", "/log"} | {
        f"/{r}/{c}" for r in robots for c in ("behaviour", "world_model", "focused_map", "tree")}
    assert set(python) == expected
    assert python["/arena"] == 1 and python["/scene"] == 600 and python["/tf"] == 2400


def test_every_channel_has_its_schema(accepted: tuple[Path, Path, Messages]) -> None:
    topics = {topic: schema for topic, schema, _, _ in accepted[2]}
    assert topics["/scene"] == topics["/arena"] == topics["/items"] == "foxglove.SceneUpdate"
    assert topics["/tf"] == "foxglove.FrameTransform" and topics["/log"] == "foxglove.Log"
    assert topics["/r2/world_model"] == "mapfocus.WorldModel"
    assert topics["/r2/focused_map"] == "mapfocus.FocusedMap"
    assert topics["/r2/behaviour"] == "mapfocus.Decision"
    assert topics["/r2/tree"] == "mapfocus.TreeStatus"


# -- schemas ------------------------------------------------------------------------------
def _validators() -> dict[str, Any]:
    schemas = {name: json.loads((ROOT / "schemas" / "foxglove" / file).read_text())
               for name, file in FOXGLOVE_SCHEMAS.items()}
    schemas |= {name: json.loads((ROOT / "schemas" / "mapfocus" / f"{name[9:]}.json")
                                 .read_text()) for name in OWN_SCHEMAS}
    out = {}
    for name, schema in schemas.items():
        cls = jsonschema.validators.validator_for(schema)
        cls.check_schema(schema)
        out[name] = cls(schema)
    return out


def test_every_message_is_valid_for_its_schema(accepted: tuple[Path, Path, Messages],
                                               faulty: Messages) -> None:
    validators = _validators()
    seen: Counter[str] = Counter()
    for topic, schema, _, message in [*accepted[2], *faulty]:
        errors = list(validators[schema].iter_errors(message))
        assert not errors, (topic, errors[0].message, errors[0].json_path)
        seen[schema] += 1
    assert set(seen) == set(FOXGLOVE_SCHEMAS) | set(OWN_SCHEMAS)


def test_the_schemas_are_wrong_for_a_wrong_message() -> None:
    """Not a vacuous check: the vendored schemas refuse what Foxglove would."""
    validators = _validators()
    log = {"timestamp": {"sec": 1, "nsec": 0}, "level": 2, "message": "m", "name": "n",
           "file": "", "line": 0}
    assert validators["foxglove.Log"].is_valid(log)
    assert not validators["foxglove.Log"].is_valid(log | {"level": 9})
    assert not validators["foxglove.Log"].is_valid(log | {"timestamp": {"sec": 1.5, "nsec": 0}})
    assert not validators["foxglove.SceneUpdate"].is_valid({"entities": [{"id": "x"}],
                                                            "deletions": []})
    assert not validators["mapfocus.TreeStatus"].is_valid(
        {"robot": "r0", "t": 0.0, "running": [], "nodes": [{"uid": 1, "name": "a",
                                                            "status": "BUSY"}]})


def test_the_vendored_schemas_are_the_ones_embedded_and_published(
        accepted: tuple[Path, Path, Messages]) -> None:
    from mcap.reader import make_reader

    with open(accepted[0], "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    embedded = {s.name: json.loads(s.data) for s in summary.schemas.values()}
    assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
    for name, file in FOXGLOVE_SCHEMAS.items():
        assert embedded[name] == json.loads((ROOT / "schemas" / "foxglove" / file).read_text())
        assert embedded[name]["title"] == name
    for name, schema in OWN_SCHEMAS.items():
        committed = (ROOT / "schemas" / "mapfocus" / f"{name[9:]}.json").read_text()
        assert committed == json.dumps(schema, indent=2, sort_keys=True) + "\n", \
            f"regenerate schemas/mapfocus/{name[9:]}.json"
        assert embedded[name] == schema
    assert (ROOT / "schemas" / "foxglove" / "LICENSE").read_text().startswith("MIT License")


# -- what the messages say ----------------------------------------------------------------
def test_scene_and_poses_are_the_traces(accepted: tuple[Path, Path, Messages]) -> None:
    _, out, messages = accepted
    steps = {}
    for line in (out / "trace.jsonl").read_text().splitlines():
        record = json.loads(line)
        if record["type"] == "step":
            steps[record["t"]] = record
    scenes = [(ns, m) for topic, _, ns, m in messages if topic == "/scene"]
    items = [(ns, m) for topic, _, ns, m in messages if topic == "/items"]
    assert 0 < len(items) <= len(scenes)
    for ns, scene in scenes[::37]:
        t = ns / 1e9
        step = steps[min(steps, key=lambda s: abs(s - t))]
        assert math.isclose(step["t"], t, abs_tol=1e-6)
        robots = {e["id"]: e for e in scene["entities"] if e["id"].startswith("robot/")}
        for rid, x, y, heading, _held, active, *_ in step["robots"]:
            disc = robots[f"robot/{rid}"]["cylinders"][0]["pose"]["position"]
            assert (disc["x"], disc["y"], disc["z"]) == (x, y, 0.025)
            arrow = robots[f"robot/{rid}"]["arrows"][0]["pose"]["orientation"]
            assert math.isclose(2 * math.atan2(arrow["z"], arrow["w"]),
                                math.remainder(heading, 2 * math.tau), abs_tol=1e-9)
            assert robots[f"robot/{rid}"]["texts"][0]["text"] == f"{rid} {active}"
        shown = [m for at, m in items if at <= ns][-1]["entities"]  # the last one by then
        assert [(e["id"], e["cylinders"][0]["pose"]["position"]["x"]) for e in shown] == [
            (f"item/{i[0]}", i[1]) for i in step["items"]]
    tf = [m for topic, _, _, m in messages if topic == "/tf"]
    assert {m["child_frame_id"] for m in tf} == {"r0", "r1", "r2", "r3"}
    assert {m["parent_frame_id"] for m in tf} == {"arena"}


def test_maps_and_trees_are_the_state_logs(accepted: tuple[Path, Path, Messages]) -> None:
    _, out, messages = accepted
    log = load_state(out)
    published: dict[str, list[float]] = {}
    for topic, _, ns, m in messages:
        robot, _, channel = topic[1:].partition("/")
        t = ns / 1e9
        assert channel in ("", "behaviour") or math.isclose(m["t"], t, abs_tol=1e-9)
        view = log.at(robot, m["t"]) if channel in ("world_model", "focused_map", "tree") \
            else None
        if channel == "world_model":
            assert view is not None and m["objects"] == view.world_model, (topic, t)
            published.setdefault(topic, []).append(m["t"])
        elif channel == "focused_map":
            assert view is not None and m["objects"] == view.focused_map, (topic, t)
        elif channel == "tree":
            assert view is not None
            assert [n["uid"] for n in m["nodes"]] == log.header["robots"][robot]["uids"]
            codes = {"IDLE": 0, "RUNNING": 1, "SUCCESS": 2, "FAILURE": 3}
            assert {n["uid"]: codes[n["status"]] for n in m["nodes"]} == view.statuses
            assert m["running"] == [n["name"] for n in m["nodes"] if n["status"] == "RUNNING"]
    for times in published.values():  # at most every MAP_PERIOD s, but at keyframes (10 s)
        assert all(b - a >= MAP_PERIOD - 1e-6 or math.isclose(b % 10, 0, abs_tol=1e-6)
                   for a, b in itertools.pairwise(times[:-1]))
        assert times[-1] == 59.95  # and the state at the end
        assert len(times) > 60


def test_decisions_and_events_are_logged(accepted: tuple[Path, Path, Messages]) -> None:
    _, out, messages = accepted
    decisions = [json.loads(x) for x in (out / "trace.jsonl").read_text().splitlines()
                 if '"type":"decision"' in x]
    behaviour = [m for topic, _, _, m in messages if topic.endswith("/behaviour")]
    assert [(m["robot"], m["t"], m["behaviour"]) for m in sorted(
        behaviour, key=lambda m: (m["t"], m["robot"]))] == [
        (d["robot"], d["t"], d["behaviour"]) for d in sorted(
            decisions, key=lambda d: (d["t"], d["robot"]))]
    logs = [m for topic, _, _, m in messages if topic == "/log"]
    assert any(m["message"].startswith("grip ") and m["level"] == 2 for m in logs)
    assert any(m["message"].startswith("send ") and m["level"] == 1 for m in logs)
    assert sum(m["name"] != "world" for m in logs) == len(decisions)


def test_faults_show_in_the_log_and_the_scene(faulty: Messages) -> None:
    logs = [(ns, m) for topic, _, ns, m in faulty if topic == "/log"]
    starts = [m for _, m in logs if m["message"].startswith("fault start leader_down stop")]
    assert len(starts) == 1 and starts[0]["level"] == 4
    stopped = starts[0]["message"].split()[-1]
    assert any(m["message"] == f"{stopped} stopped" and m["level"] == 4 for _, m in logs)
    at = next(ns for ns, m in logs if m["message"] == f"{stopped} stopped")
    later = [m for topic, _, ns, m in faulty if topic == "/scene" and ns >= at]
    label = next(e for e in later[-1]["entities"] if e["id"] == f"robot/{stopped}")
    assert label["texts"][0]["text"].endswith(" STOPPED")
    assert label["cylinders"][0]["color"] == {"r": 0.9, "g": 0.1, "b": 0.1, "a": 1.0}


# -- the converter and determinism --------------------------------------------------------
def test_the_converter_writes_the_runs_bytes(accepted: tuple[Path, Path, Messages],
                                             tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    mcap, out, messages = accepted
    assert main(["mcap", str(out), "-o", str(tmp_path / "again.mcap")]) == 0
    assert f"{len(messages)} messages on 21 channels" in capsys.readouterr().out
    assert (tmp_path / "again.mcap").read_bytes() == mcap.read_bytes()


def test_a_run_with_and_without_out_writes_the_same_mcap(
        accepted: tuple[Path, Path, Messages], tmp_path: Path) -> None:
    """The state log and the MCAP each make their own records: --out changes nothing."""
    short = [FORAGING, "--time-limit", "6", "--quiet", "--json"]
    assert main(["run", *short, "--mcap", str(tmp_path / "a.mcap")]) == 0
    assert main(["run", *short, "--mcap", str(tmp_path / "b.mcap"),
                 "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()


@pytest.mark.slow  # two processes
def test_the_same_seed_writes_the_same_bytes_in_two_processes(tmp_path: Path) -> None:
    paths = [tmp_path / "1.mcap", tmp_path / "2.mcap"]
    procs = [subprocess.Popen([sys.executable, "-m", "mapfocus.cli", "run", FORAGING,
                               "--robots", "3", "--time-limit", "8", "--quiet", "--json",
                               "--mcap", str(p)], stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE) for p in paths]
    for p in procs:
        assert p.wait(timeout=120) == 0, p.stderr.read() if p.stderr else ""
        if p.stderr:
            p.stderr.close()
    one, two = (p.read_bytes() for p in paths)
    assert one == two and len(one) > 10_000


def test_a_run_folder_without_its_state_log_is_a_named_error(
        accepted: tuple[Path, Path, Messages], tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    old = tmp_path / "old-run"
    old.mkdir()
    shutil.copy(accepted[1] / "trace.jsonl", old / "trace.jsonl")
    assert main(["mcap", str(old), "-o", str(tmp_path / "x.mcap")]) == 1
    err = capsys.readouterr().err
    assert "no state log" in err and "run again with --out" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.mcap").exists()


def test_a_damaged_trace_is_a_named_error_and_leaves_no_file(
        accepted: tuple[Path, Path, Messages], tmp_path: Path) -> None:
    bad = tmp_path / "bad-run"
    bad.mkdir()
    shutil.copy(accepted[1] / STATE_FILE, bad / STATE_FILE)
    lines = (accepted[1] / "trace.jsonl").read_text().splitlines()
    (bad / "trace.jsonl").write_text("\n".join([*lines[:50], "{oops", *lines[51:]]) + "\n")
    with pytest.raises(McapError, match=r"trace.jsonl:51: not a JSON line"):
        convert(bad, tmp_path / "x.mcap")
    assert not (tmp_path / "x.mcap").exists()
    (bad / "trace.jsonl").write_text(lines[1] + "\n")
    with pytest.raises(McapError, match=r"trace.jsonl:1: not a trace"):
        convert(bad, tmp_path / "x.mcap")


def test_both_engines_write_the_same_mcap(tmp_path: Path) -> None:
    from mapfocus.lang.scenario import load_scenario
    from mapfocus.sim.mcaplog import McapRecorder
    from mapfocus.sim.run import run_scenario

    sc = load_scenario(FAULTS).with_overrides(robots=3)
    for engine in ("fast", "reference"):
        run_scenario(sc, time_limit=4.0, engine=engine,
                     observers=[McapRecorder(tmp_path / f"{engine}.mcap")])
    fast, reference = ((tmp_path / f"{e}.mcap").read_bytes() for e in ("fast", "reference"))
    assert fast == reference and len(fast) > 10_000


def test_without_the_mcap_extra_the_commands_say_so_in_one_line(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "mcap" else real(name, *a))
    monkeypatch.delitem(sys.modules, "mapfocus.sim.mcaplog", raising=False)
    for argv in (["mcap", str(tmp_path), "-o", str(tmp_path / "r.mcap")],
                 ["run", FORAGING, "--time-limit", "1", "--quiet",
                  "--mcap", str(tmp_path / "r.mcap")]):
        assert main(argv) == 1
        assert capsys.readouterr().err.strip().splitlines() == [
            "mapfocus: error: mcap is not installed; it comes with the 'mcap' extra: "
            "python3 -m pip install 'mapfocus[mcap]'"]
    assert not (tmp_path / "r.mcap").exists()
