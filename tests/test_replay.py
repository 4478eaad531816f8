"""The browser replay (``mapfocus replay DIR``) and the live page (``run --live``), issue 15.

The quick tests check the run folder's reader, the server's endpoints and
the live feed without a browser. The slow ones drive Debian's chromium,
headless, through playwright (never playwright's own browsers): a route
handler aborts every request to a host other than 127.0.0.1/localhost and
the test fails if the page made one (the page works offline). What the
page draws is read from its data attributes (``data-robot`` with ``data-x``,
``data-y`` in arena metres, ``data-behaviour``; ``data-object`` in the map
panels) and compared with ``trace.jsonl`` and the state log. Screenshots go
to ``$MAPFOCUS_ARTIFACTS`` (or the test's tmp folder), never into the tree.
"""

from __future__ import annotations

import contextlib
import http.client
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import pytest

from mapfocus.cli import main
from mapfocus.sim.statelog import load_state
from mapfocus.viz.replay.data import ReplayError, RunData, load_run
from mapfocus.viz.replay.live import LiveFeed
from mapfocus.viz.replay.server import STATIC_FILES, ReplayServer

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = str(ROOT / "scenarios" / "foraging.yaml")
CHROMIUM = "/usr/lib/chromium/chromium"
LOOPBACK = ("127.0.0.1", "localhost")


# -- helpers ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 25 s run of 4 robots, as ``mapfocus run --out`` writes it."""
    out = tmp_path_factory.mktemp("replay") / "out"
    code = main(["run", SCENARIO, "--robots", "4", "--seed", "1", "--time-limit", "25",
                 "--out", str(out), "--quiet", "--json"])
    assert code == 0
    return out


def _trace(folder: Path) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The step and decision records of ``folder``'s trace."""
    records = [json.loads(line) for line in (folder / "trace.jsonl").read_text().splitlines()]
    return ([r for r in records if r["type"] == "step"],
            [r for r in records if r["type"] == "decision"])


def _get(url: str) -> tuple[int, Any]:
    parts = urlsplit(url)
    conn = http.client.HTTPConnection(parts.hostname, parts.port, timeout=10)
    try:
        conn.request("GET", parts.path + (f"?{parts.query}" if parts.query else ""))
        resp = conn.getresponse()
        body = resp.read()
        kind = resp.getheader("Content-Type", "")
        return resp.status, json.loads(body) if kind.startswith("application/json") else body
    finally:
        conn.close()


@contextlib.contextmanager
def _serving(run: RunData) -> Iterator[ReplayServer]:
    server = ReplayServer(run, port=0).start()
    try:
        yield server
    finally:
        server.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_port(port: int, timeout: float = 30.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), 0.2):
            return
        time.sleep(0.05)
    raise AssertionError(f"nothing listens on port {port} after {timeout} s")


def _artifacts(tmp_path: Path) -> Path:
    folder = Path(os.environ.get("MAPFOCUS_ARTIFACTS") or tmp_path / "artifacts")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


# -- the run folder's reader --------------------------------------------------------------
def _folder(tmp_path: Path, lines: list[str]) -> Path:
    (tmp_path / "trace.jsonl").write_text("".join(line + "\n" for line in lines))
    return tmp_path


HEADER = json.dumps({"type": "header", "arena": {"width": 4, "height": 4, "home": [0, 0, 1, 1]},
                     "robots": [{"id": "r0"}]})
STEP = json.dumps({"type": "step", "t": 0.0, "robots": [["r0", 1, 1, 0, None, "GO", 1, 1]],
                   "items": [], "events": []})


@pytest.mark.parametrize(("lines", "expect"), [
    (["{nope"], "trace.jsonl:1: damaged trace: not a JSON record"),
    ([STEP], "trace.jsonl:1: damaged trace: the first record is not the header"),
    ([HEADER], "damaged trace: it has no step"),
    ([], "damaged trace: it is empty"),
    ([HEADER, "[1, 2]"], "trace.jsonl:2: damaged trace: a record is a JSON object"),
    ([HEADER, STEP.replace('"t": 0.0', '"t": "soon"')], "trace.jsonl:2: damaged trace: t is"),
    ([HEADER, STEP.replace('["r0", 1, 1', '["r0", "x", 1')], "robot r0's pose"),
    ([HEADER, STEP, STEP.replace('"events": []', '"events": [3]')], "trace.jsonl:3:"),
    ([HEADER.replace('"width": 4', '"width": -4'), STEP], "arena.width is not > 0"),
    ([HEADER, STEP, HEADER], "trace.jsonl:3: damaged trace: a second header"),
])
def test_a_damaged_trace_is_one_located_line(tmp_path: Path, lines: list[str],
                                             expect: str) -> None:
    with pytest.raises(ReplayError) as err:
        load_run(_folder(tmp_path, lines))
    assert expect in str(err.value) and "\n" not in str(err.value)


def test_a_folder_that_is_no_run(tmp_path: Path) -> None:
    with pytest.raises(ReplayError, match="no such folder"):
        load_run(tmp_path / "missing")
    (tmp_path / "file").write_text("x")
    with pytest.raises(ReplayError, match="not a folder"):
        load_run(tmp_path / "file")
    with pytest.raises(ReplayError, match=r"not a run folder: it has no trace\.jsonl"):
        load_run(tmp_path)
    (tmp_path / "trace.jsonl").write_bytes(b"\xff\xfe\x00junk\n")
    with pytest.raises(ReplayError, match="not UTF-8"):
        load_run(tmp_path)


def test_a_damaged_state_log_is_refused(tmp_path: Path) -> None:
    _folder(tmp_path, [HEADER, STEP])
    (tmp_path / "state.jsonl.gz").write_bytes(b"not a log\n")
    with pytest.raises(ReplayError, match="damaged state log"):
        load_run(tmp_path)


def test_a_run_without_state_log_shows_focus_json(run_dir: Path, tmp_path: Path) -> None:
    for name in ("trace.jsonl", "focus.json"):
        shutil.copy(run_dir / name, tmp_path / name)
    run = load_run(tmp_path)
    focus = json.loads((run_dir / "focus.json").read_text())
    got = run.state_at(focus["robot"], 3.0)
    assert got["source"] == "focus.json" and "only recorded instant" in got["note"]
    assert [o["id"] for o in got["focused_map"]] == [o["id"] for o in focus["focused_map"]]
    other = run.state_at("r3", 3.0)
    assert other["focused_map"] == [] and "holds robot r0 only" in other["note"]


# -- the server, without a browser ---------------------------------------------------------
def test_the_endpoints_answer_what_the_files_hold(run_dir: Path) -> None:
    steps, decisions = _trace(run_dir)
    log = load_state(run_dir)
    with _serving(load_run(run_dir)) as server:
        url = server.url
        status, info = _get(url + "api/run")
        assert status == 200 and info["steps"] == len(steps) and info["done"]
        assert info["state_source"] == "state log" and not info["live"]
        assert info["t1"] == steps[-1]["t"] and info["summary"]["robots"] == 4
        _, frames = _get(url + "api/frames?start=10&stop=12")
        assert frames["frames"] == steps[10:12]
        _, at = _get(url + "api/at?t=12.01")
        assert at["step"]["t"] == 12.0 and at["step"] == steps[at["index"]]
        _, ds = _get(url + "api/decisions?start=3")
        assert ds["decisions"] == decisions[3:]
        _, st = _get(url + "api/state?robot=r1&t=12")
        view = log.at("r1", 12.0)
        assert [o["id"] for o in st["focused_map"]] == [o["id"] for o in view.focused_map]
        assert [o["id"] for o in st["world_model"]] == [o["id"] for o in view.world_model]
        statuses = []

        def walk(node: dict[str, Any]) -> None:
            statuses.append(node["status"])
            for c in node["children"]:
                walk(c)
        walk(st["tree"])
        assert "RUNNING" in statuses and set(statuses) <= {"IDLE", "RUNNING", "SUCCESS",
                                                           "FAILURE"}
        for name in STATIC_FILES:
            status, body = _get(url + "static/" + name)
            assert status == 200 and body
        status, page = _get(url)
        assert status == 200 and b"app.js" in page


@pytest.mark.parametrize(("query", "status", "expect"), [
    ("api/state?robot=zz&t=1", 400, "no robot 'zz'"),
    ("api/state?t=1", 400, "robot is needed"),
    ("api/state?robot=r0&t=nan", 400, "finite number"),
    ("api/state?robot=r0&t=soon", 400, "a number"),
    ("api/frames?start=x", 400, "an integer"),
    ("api/at", 400, "t is needed"),
    ("api/nothing", 404, "no such page"),
    ("static/../data.py", 404, "no such page"),
    ("etc/passwd", 404, "no such page"),
])
def test_a_bad_request_is_a_json_error(run_dir: Path, query: str, status: int,
                                       expect: str) -> None:
    with _serving(load_run(run_dir)) as server:
        got, body = _get(server.url + query)
    assert got == status and expect in body["error"]


def test_another_host_name_is_refused(run_dir: Path) -> None:
    """DNS rebinding: a page of evil.example renamed to 127.0.0.1 sends its own Host."""
    with _serving(load_run(run_dir)) as server:
        for host, status in (("evil.example", 403), (f"evil.example:{server.port}", 403),
                             (f"localhost:{server.port}", 200), ("127.0.0.1", 200)):
            conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
            conn.request("GET", "/api/run", headers={"Host": host})
            got = conn.getresponse()
            got.read()
            conn.close()
            assert got.status == status, host


def test_the_page_fetches_nothing_from_elsewhere() -> None:
    """No CDN, no external font: the only absolute URL in the page's files is
    the SVG namespace (a name, never fetched)."""
    import re
    from importlib import resources

    for name in STATIC_FILES:
        text = resources.files("mapfocus.viz.replay").joinpath("static", name).read_text()
        urls = set(re.findall(r"(?:https?:)?//[a-z0-9.-]+\.[a-z]{2,}[^\s\"')]*", text))
        assert urls <= {"http://www.w3.org/2000/svg"}, (name, urls)
        assert "@import" not in text and "url(" not in text


def test_a_port_in_use_is_one_line(run_dir: Path) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(ReplayError, match=f"port {port} on 127.0.0.1 is in use"):
            ReplayServer(RunData.empty(), port=port)


def test_the_cli_errors(run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["replay", str(tmp_path / "missing")]) == 1
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and "no such folder" in err
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        assert main(["replay", str(run_dir), "--port", str(port)]) == 1
        assert "is in use" in capsys.readouterr().err
        assert main(["run", SCENARIO, "--robots", "2", "--time-limit", "1", "--quiet",
                     "--live", "--port", str(port)]) == 1
        assert "is in use" in capsys.readouterr().err
    assert main(["replay", str(run_dir), "--port", "0", "--bind", "300.1.1.1"]) == 1
    err = capsys.readouterr().err
    assert "cannot listen on 300.1.1.1" in err and err.count("\n") == 1


def test_replay_serves_until_its_time_is_up(run_dir: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    port = _free_port()
    done: list[int] = []
    thread = threading.Thread(target=lambda: done.append(main(
        ["replay", str(run_dir), "--port", str(port), "--serve-for", "0.8"])))
    thread.start()
    _wait_port(port)
    status, info = _get(f"http://127.0.0.1:{port}/api/run")
    thread.join(10)
    assert status == 200 and info["steps"] > 0 and done == [0]
    assert f"at http://127.0.0.1:{port}/" in capsys.readouterr().out


# -- the live feed ------------------------------------------------------------------------
@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_the_live_feed_holds_the_trace_and_changes_nothing(tmp_path: Path, engine: str) -> None:
    from mapfocus.lang.scenario import load_scenario
    from mapfocus.sim.run import run_scenario

    sc = load_scenario(SCENARIO).with_overrides(robots=4)
    plain = run_scenario(sc, time_limit=4.0, engine="fast")
    run = RunData.empty(live=True)
    feed = LiveFeed(run)
    with _serving(run) as server:
        assert feed.state("r1") is None  # asked for: copied from the next step on
        watched = run_scenario(sc, time_limit=4.0, out_dir=tmp_path, observers=[feed],
                               engine=engine)
        steps, decisions = _trace(tmp_path)
        assert run.steps == steps and run.decisions == decisions and run.done.is_set()
        got = feed.state("r1")
        assert got is not None and got["tree"]["status"] in ("RUNNING", "SUCCESS")
        # the stream of a finished run: every step in batches, then its end
        text = _stream(server.port, "from=0")
        rest = _stream(server.port, f"from={len(steps) - 2}&decisions={len(decisions) - 1}")
    assert watched.trace_sha256 == plain.trace_sha256
    batches = [json.loads(line[6:]) for line in text.splitlines() if line.startswith("data: ")]
    assert text.rstrip().splitlines()[-2] == "event: end"
    assert [s for b in batches[:-1] for s in b["steps"]] == steps
    assert [d for b in batches[:-1] for d in b["decisions"]] == decisions
    # a page that reconnects says what it holds: nothing is sent twice
    first = json.loads(rest.splitlines()[1][6:])
    assert first["steps"] == steps[-2:] and first["decisions"] == decisions[-1:]


def _stream(port: int, query: str) -> str:
    """The whole event stream of a finished run (it ends with the run)."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        conn.request("GET", "/api/events?" + query)
        return conn.getresponse().read().decode()
    finally:
        conn.close()


# -- in a real browser --------------------------------------------------------------------
@contextlib.contextmanager
def _browser() -> Iterator[tuple[Any, list[str]]]:
    """A headless chromium page whose requests off this machine are aborted
    (and listed: the test fails on any)."""
    from playwright.sync_api import sync_playwright

    exe = CHROMIUM if os.path.exists(CHROMIUM) else shutil.which("chromium")
    assert exe, "Debian's chromium is needed (tools/test-deps.sh installs it)"
    outside: list[str] = []

    def guard(route: Any) -> None:
        url = route.request.url
        if urlsplit(url).hostname not in LOOPBACK:
            outside.append(url)
            route.abort()
        else:
            route.continue_()

    with sync_playwright() as p:
        # --disable-dev-shm-usage: a container's /dev/shm is often 64 MB, too
        # small for chromium's renderer; no GPU in CI either.
        browser = p.chromium.launch(executable_path=exe, headless=True, args=[
            "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu"])
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.route("**/*", guard)
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            yield page, outside
            assert not errors, errors
        finally:
            browser.close()
    assert not outside, f"the page asked for other hosts: {outside}"


def _drawn(page: Any) -> dict[str, tuple[float, float, str]]:
    rows = page.eval_on_selector_all(
        "#arena [data-robot]",
        "els => els.map(e => [e.dataset.robot, +e.dataset.x, +e.dataset.y, e.dataset.behaviour])")
    return {r[0]: (r[1], r[2], r[3]) for r in rows}


def _check_drawn(page: Any, step: dict[str, Any]) -> None:
    drawn = _drawn(page)
    assert sorted(drawn) == sorted(r[0] for r in step["robots"])
    for rid, x, y, _h, _held, behaviour, *_ in step["robots"]:
        dx, dy, db = drawn[rid]
        assert abs(dx - x) <= 0.01 and abs(dy - y) <= 0.01, (rid, step["t"])
        assert db == behaviour


def _seek(page: Any, index: int) -> None:
    page.locator("#slider").fill(str(index))
    page.wait_for_function(f"document.getElementById('arena').dataset.index === '{index}'")


def _focused_ids(page: Any, robot: str, t: float) -> list[str]:
    page.wait_for_function(
        "([r, t]) => { const f = document.getElementById('focus');"
        " return f.dataset.stateRobot === r && Number(f.dataset.askedT) === t; }",
        arg=[robot, t])
    return sorted(page.eval_on_selector_all(
        "#focused-map [data-object]", "els => els.map(e => e.dataset.object)"))


@pytest.mark.slow
def test_the_replay_page_in_chromium(run_dir: Path, tmp_path: Path) -> None:
    steps, decisions = _trace(run_dir)
    log = load_state(run_dir)
    port = _free_port()
    proc = subprocess.Popen([sys.executable, "-m", "mapfocus.cli", "replay", str(run_dir),
                             "--port", str(port)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        _wait_port(port)
        with _browser() as (page, _):
            page.goto(f"http://127.0.0.1:{port}/")
            page.wait_for_selector("body[data-ready=true]")
            # robots where the trace says, at two times; the behaviours change
            i1, i2 = 0, next(i for i, s in enumerate(steps) if s["t"] >= 20.0)
            behaviours = []
            for i in (i1, i2):
                _seek(page, i)
                _check_drawn(page, steps[i])
                behaviours.append(sorted(b for _, _, b in _drawn(page).values()))
                shown = page.locator("#decisions li:not(.future)").count()
                assert shown == sum(d["t"] <= steps[i]["t"] + 1e-9 for d in decisions)
            assert behaviours[0] != behaviours[1]
            # choosing a robot shows its focused map: the state log's objects then
            t = steps[i2]["t"]
            robot = max(log.robots, key=lambda r: len(log.at(r, t).focused_map))
            page.select_option("#robot-select", robot)
            expected = sorted(o["id"] for o in log.at(robot, t).focused_map)
            assert expected and _focused_ids(page, robot, t) == expected
            assert page.locator("#tree li[data-status=RUNNING]").count() >= 1
            page.screenshot(path=str(_artifacts(tmp_path) / "replay.png"), full_page=True)
            # play: the time moves on
            _seek(page, 10)
            page.locator("#play").click()
            page.wait_for_function(
                f"Number(document.getElementById('time').dataset.t) > {steps[12]['t']}")
            page.locator("#play").click()
    finally:
        proc.send_signal(signal.SIGINT)  # Ctrl-C: the normal end
        out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert f"at http://127.0.0.1:{port}/ (Ctrl-C to stop)" in out


@pytest.mark.slow
def test_faults_show_in_the_page(tmp_path: Path) -> None:
    """A stopped robot is drawn grey and crossed, the fault in the event log in red."""
    out = tmp_path / "out"
    assert main(["run", str(ROOT / "scenarios" / "faults" / "leader-stopped.yaml"), "--robots",
                 "4", "--seed", "1", "--time-limit", "20", "--out", str(out), "--quiet",
                 "--json"]) == 0
    steps, _ = _trace(out)
    stopped = next(i for i, s in enumerate(steps) if s.get("stopped"))
    robot = steps[stopped]["stopped"][0]
    fault = next(e for e in steps[stopped]["events"] if e.startswith("fault start"))
    with _serving(load_run(out)) as server, _browser() as (page, _):
        page.goto(server.url)
        page.wait_for_selector("body[data-ready=true]")
        marked = f"#arena [data-robot={robot}]"
        _seek(page, stopped - 1)
        assert page.locator(marked).get_attribute("data-stopped") == "false"
        assert page.locator("#events li.fault:not(.future)").count() == 0
        _seek(page, len(steps) - 1)
        assert page.locator(marked).get_attribute("data-stopped") == "true"
        assert "stopped" in page.locator(marked).get_attribute("class")
        shown = page.locator("#events li.fault:not(.future)")
        assert shown.count() == 1 and fault in shown.inner_text()


@pytest.mark.slow
def test_the_live_page_in_chromium(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, port = tmp_path / "out", _free_port()
    codes: list[int] = []
    argv = ["run", SCENARIO, "--robots", "4", "--seed", "2", "--time-limit", "40",
            "--pace", "8", "--live", "--port", str(port), "--live-exit", "--out", str(out),
            "--quiet", "--json"]
    thread = threading.Thread(target=lambda: codes.append(main(argv)))
    thread.start()
    seen: list[tuple[int, dict[str, tuple[float, float, str]]]] = []
    try:
        _wait_port(port)
        with _browser() as (page, _):
            page.goto(f"http://127.0.0.1:{port}/")
            page.wait_for_selector("body[data-ready=true]")
            assert page.locator("#live-status").inner_text() == "live: running"
            t1 = float(page.locator("#time").get_attribute("data-t"))
            page.wait_for_function(f"Number(document.getElementById('time').dataset.t) > {t1 + 2}")
            for _ in range(2):  # what is drawn at two times, checked against the trace below
                index = int(page.locator("#arena").get_attribute("data-index"))
                _seek(page, index)  # hold it there to read it
                seen.append((index, _drawn(page)))
                page.locator("#follow").click()
                page.wait_for_timeout(500)
            page.select_option("#robot-select", "r2")
            page.wait_for_function("(f => f.dataset.stateRobot === 'r2' && f.dataset.source === "
                                   "'live' && f.dataset.stateT !== '')"
                                   "(document.getElementById('focus'))")
            state_t = float(page.locator("#focus").get_attribute("data-state-t"))
            live_ids = sorted(page.eval_on_selector_all(
                "#focused-map [data-object]", "els => els.map(e => e.dataset.object)"))
            page.screenshot(path=str(_artifacts(tmp_path) / "live.png"))
            page.wait_for_selector("body[data-done=true]", timeout=30000)
    finally:
        thread.join(60)
    assert codes == [0]
    steps, _ = _trace(out)
    assert seen[1][0] > seen[0][0]
    for index, drawn in seen:
        step = steps[index]
        for rid, x, y, _h, _held, behaviour, *_ in step["robots"]:
            assert abs(drawn[rid][0] - x) <= 0.01 and abs(drawn[rid][1] - y) <= 0.01
            assert drawn[rid][2] == behaviour
    assert live_ids == sorted(o["id"] for o in load_state(out).at("r2", state_t).focused_map)
    assert f"live page at http://127.0.0.1:{port}/" in capsys.readouterr().err
