"""The Groot2 live monitor, .btlog files and the terminal team view, against
BehaviorTree.CPP 4's own Groot2Publisher and FileLogger (behaviortreepy).

Everything talks over loopback only (clients connect to 127.0.0.1; the
ports are picked free by :func:`free_base`). BT.CPP's publisher itself binds
``tcp://*:PORT`` (it has no address option); nothing connects to it but
these tests, on 127.0.0.1.
"""

from __future__ import annotations

import json
import math
import socket
import threading
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path
from typing import Any

# pyzmq and the real engine (behaviortreepy) are in the dev extras: imported,
# not importorskip'd, so a missing one fails the suite instead of skipping the
# comparison with BT.CPP's own publisher.
import behaviortreepy as bt
import py_trees
import pytest
import zmq
from py_trees.common import Status

from mapfocus.bt import btcpp, groot2
from mapfocus.bt.btlog import BtlogError, BtlogWriter, read_btlog
from mapfocus.bt.build import build_tree, walk
from mapfocus.bt.groot2 import (
    Groot2Client,
    Groot2Server,
    RequestType,
    StatusTracker,
    decode_reply_header,
    decode_status,
    decode_transitions,
    encode_request_header,
)
from mapfocus.cli import main
from mapfocus.lang.treespec import Composite, Decorator, Leaf, Node, SubtreeCall

SCENARIO = "scenarios/foraging.yaml"
VALID_CODES = {0, 1, 2, 3, 4, 11, 12, 13}


# -- helpers ------------------------------------------------------------------------------
def _free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def free_base(n: int) -> int:
    """A base port with ``n`` consecutive free ports on loopback."""
    for _ in range(100):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            base = int(s.getsockname()[1])
        if base + n <= 65535 and all(_free(base + i) for i in range(n)):
            return base
    raise RuntimeError("no free ports")


def request(sock: Any, type_: str, *extra: bytes, uid: int = 0x0A0B0C0D) -> list[bytes]:
    sock.send_multipart([encode_request_header(ord(type_), uid), *extra])
    assert sock.poll(3000), f"no reply to {type_!r}"
    return list(sock.recv_multipart())


@pytest.fixture
def ctx() -> Iterator[Any]:
    context = zmq.Context()
    yield context
    context.term()


def req_socket(ctx: Any, port: int) -> Any:
    sock = ctx.socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.connect(f"tcp://127.0.0.1:{port}")
    return sock


# -- the same tree in both engines --------------------------------------------------------
#: Built-in kinds only (so that BT.CPP's scripted copy has exactly the export's
#: nodes and uids) and an HLB as a subtree.
SPEC: Node = Composite("root", "selector", memory=False, children=(
    Composite("first", "sequence", memory=True, children=(
        Leaf("guard", "condition", "true"),
        Decorator("not", "inverter", Leaf("x", "action", "wander")))),
    Composite("HLB", "sequence", memory=False, children=(
        Leaf("c", "condition", "true"), Leaf("w", "action", "wander")),
        call=SubtreeCall("HLB", {})),
    Decorator("anyway", "failure_is_success", Leaf("y", "action", "wander"))))

#: Per tick, what each leaf (by its spec walk index) answers.
SCRIPT = [
    {2: "SUCCESS", 4: "RUNNING"},
    {4: "SUCCESS", 6: "SUCCESS", 7: "RUNNING"},
    {2: "FAILURE", 6: "SUCCESS", 7: "SUCCESS", 9: "RUNNING"},
    {2: "SUCCESS", 4: "RUNNING"},
    {4: "FAILURE", 6: "FAILURE", 9: "FAILURE"},
]


def _answer(index: int, tick: int) -> str:
    return SCRIPT[tick].get(index, "FAILURE")


class _Leaf(py_trees.behaviour.Behaviour):  # type: ignore[misc]
    def __init__(self, name: str, index: int, clock: list[int]) -> None:
        super().__init__(name)
        self.index, self.clock = index, clock

    def update(self) -> Status:
        return Status[_answer(self.index, self.clock[0])]


def _py_tree(spec: Node, clock: list[int]) -> py_trees.behaviour.Behaviour:
    index = {id(n): i for i, n in enumerate(spec.walk())}
    return build_tree(spec, make_leaf=lambda leaf: _Leaf(leaf.name, index[id(leaf)], clock),
                      clock=lambda: 0.0, lean=False)


def _bt_tree(spec: Node, clock: list[int]) -> Any:
    xml, _ = btcpp.tree_xml_with_uids(spec)
    positions = btcpp.uid_positions(spec)

    def leaf(node: Any) -> Any:
        return getattr(bt.NodeStatus, _answer(positions[int(node.name()) - 1], clock[0]))

    f = bt.BehaviorTreeFactory()
    f.register_simple_stateful_action(btcpp.SCRIPTED, leaf, leaf, lambda node: None)
    f.register_behavior_tree_from_text(btcpp.scripted_copy(xml))
    return f.create_tree("MainTree")


def _mapfocus_server(spec: Node, root: Any, port: int) -> tuple[Groot2Server, StatusTracker]:
    xml, _ = btcpp.tree_xml_with_uids(spec)
    behaviours = list(walk(root))
    positions = btcpp.uid_positions(spec)
    order = [int(e.get("_uid", "0")) for e in ET.fromstring(xml).iter() if "_uid" in e.attrib]
    tracker = StatusTracker([(uid, behaviours[positions[uid - 1]]) for uid in order])
    server = Groot2Server(xml, port, board_name="MainTree", initial_status=tracker.buffer)
    return server.start(), tracker


def _uid_order(xml: str) -> list[int]:
    return [int(e.attrib["_uid"]) for e in ET.fromstring(xml).iter() if "_uid" in e.attrib]


def test_replies_have_btcpps_layout_and_status_encoding(ctx: Any) -> None:
    """The same requests to BT.CPP's Groot2Publisher and to mapfocus's server
    for the same tree, ticked with the same leaf statuses: the same headers,
    part counts, uids in the same order, the same status encoding."""
    base = free_base(4)
    clock = [0]
    py_root = _py_tree(SPEC, clock)
    tree = _bt_tree(SPEC, clock)
    publisher = bt.Groot2Publisher(tree, base)
    ours, tracker = _mapfocus_server(SPEC, py_root, base + 2)
    theirs_sock, ours_sock = req_socket(ctx, base), req_socket(ctx, base + 2)
    try:
        t_tree = request(theirs_sock, "T", uid=0x01020304)
        o_tree = request(ours_sock, "T", uid=0x01020304)
        for reply in (t_tree, o_tree):
            assert len(reply) == 2 and len(reply[0]) == 22
            head = decode_reply_header(reply[0])
            assert (head.request.protocol, head.request.type, head.request.unique_id) == (
                2, ord("T"), 0x01020304)
            assert head.tree_id[6] >> 4 == 4 and head.tree_id[8] >> 6 == 2  # UUID v4 layout
        # the uids are BT.CPP's own: its copy names each node by mapfocus's uid
        theirs_xml = t_tree[1].decode()
        named = {int(e.attrib["name"]): int(e.attrib["_uid"])
                 for e in ET.fromstring(theirs_xml).iter()
                 if "_uid" in e.attrib and "name" in e.attrib}
        assert named and all(k == v for k, v in named.items())
        assert _uid_order(o_tree[1].decode()) == _uid_order(theirs_xml)

        shown: set[int] = set()
        for tick in range(len(SCRIPT)):
            clock[0] = tick
            tree.tick_exactly_once()
            py_root.tick_once()
            changed = tracker.update()
            ours.publish(tracker.buffer, changed)
            t_status, o_status = request(theirs_sock, "S"), request(ours_sock, "S")
            assert [len(p) for p in t_status] == [len(p) for p in o_status] == [22, 33]
            t_pairs, o_pairs = decode_status(t_status[1]), decode_status(o_status[1])
            assert [u for u, _ in t_pairs] == [u for u, _ in o_pairs]
            assert {c for _, c in t_pairs} | {c for _, c in o_pairs} <= VALID_CODES
            shown |= {c for _, c in o_pairs}
            # Both engines agree on what is RUNNING after a tick (BT.CPP resets
            # finished children to IDLE where py_trees keeps their status).
            assert {u for u, c in t_pairs if c == 1} == {u for u, c in o_pairs if c == 1}, tick
        assert shown & {11, 12, 13}  # idle-after codes, as BT.CPP's

        for type_, extra in [("B", [b"MainTree;nope"]), ("B", []), ("D", []), ("A", []),
                             ("X", []), ("R", [b'{"uid": 1, "position": 0}']),
                             ("U", [b'{"uid": 1, "position": 0, "desired_status": "SUCCESS",'
                                    b' "remove_when_done": true}']),
                             ("r", []), ("Z", []), ("t", [])]:
            t_reply, o_reply = request(theirs_sock, type_, *extra), request(ours_sock, type_,
                                                                              *extra)
            assert [len(p) for p in t_reply] == [len(p) for p in o_reply], type_
            if t_reply[0] == b"error" or type_ in "BDAX":
                assert t_reply[1:] == o_reply[1:], type_
                assert t_reply[0][:6] == o_reply[0][:6], type_
        for sock in (theirs_sock, ours_sock):  # a header that is not 6 bytes
            sock.send_multipart([b"abc"])
            assert sock.poll(3000)
            assert sock.recv_multipart() == [b"error", b"wrong request header"]
        # recording: start answers the wall clock in microseconds; transitions are 9 bytes
        t_start, o_start = request(theirs_sock, "r", b"start"), request(ours_sock, "r", b"start")
        assert abs(int(t_start[1]) - int(o_start[1])) < 60_000_000
        clock[0] = 0
        tree.tick_exactly_once()
        py_root.tick_once()
        changed = tracker.update()
        ours.publish(tracker.buffer, changed)
        t_tr, o_tr = request(theirs_sock, "t"), request(ours_sock, "t")
        for reply in (t_tr, o_tr):
            records = decode_transitions(reply[1])
            assert records and {uid for _, uid, _ in records} <= set(_uid_order(theirs_xml))
            assert all(0 <= us < 60_000_000 and st in (0, 1, 2, 3) for us, _, st in records)
        assert request(ours_sock, "t")[1] == b""  # taken: emptied, as BT.CPP
        for sock in (theirs_sock, ours_sock):
            assert len(request(sock, "r", b"stop")) == 1
    finally:
        theirs_sock.close(0)
        ours_sock.close(0)
        ours.close()
        del publisher


def test_a_blackboard_reply_is_btcpps_bytes(ctx: Any) -> None:
    """The same blackboard values in a BT.CPP tree and published to mapfocus's
    server: the same MessagePack bytes (sorted keys, compact floats, a bool
    as BT.CPP's Any keeps it: an integer)."""
    base = free_base(4)
    values = {"decision": "GET-ITEM", "n": 3, "big": 70000, "neg": -40, "x": 0.5, "y": 0.1,
              "ok": True, "long": "a" * 40}
    tree = bt.BehaviorTreeFactory().create_tree_from_text(
        '<root BTCPP_format="4" main_tree_to_execute="T">'
        '<BehaviorTree ID="T"><AlwaysSuccess/></BehaviorTree></root>')
    board = tree.root_blackboard()
    for key, value in values.items():
        setter = {bool: board.set_bool, int: board.set_int, float: board.set_double,
                  str: board.set_string}[type(value)]
        setter(key, value)
    publisher = bt.Groot2Publisher(tree, base)
    server = Groot2Server("<root/>", base + 2, board_name="T").start()
    server.publish(b"", board=values)
    theirs_sock, ours_sock = req_socket(ctx, base), req_socket(ctx, base + 2)
    try:
        for names in (b"T", b"T;other", b"other"):
            theirs, ours = request(theirs_sock, "B", names), request(ours_sock, "B", names)
            assert theirs[1] == ours[1], names
            assert theirs[0][:6] == ours[0][:6]
    finally:
        theirs_sock.close(0)
        ours_sock.close(0)
        server.close()
        del publisher


def test_hooks_are_refused_and_bad_json_is_an_error_reply(ctx: Any) -> None:
    port = free_base(2)
    with Groot2Server("<root/>", port) as server:
        sock = req_socket(ctx, port)
        reply = request(sock, "I", b'{"uid": 1, "position": 0, "enabled": true, "mode": 0,'
                                   b' "once": false, "desired_status": "SUCCESS"}')
        assert reply[0] == b"error" and b"breakpoints" in reply[1]
        reply = request(sock, "R", b"not json")
        assert reply[0] == b"error" and len(reply) == 2
        assert request(sock, "S")[1] == b""  # still serving
        sock.close(0)
        assert server.served == 3


def test_status_buffer_is_never_torn(ctx: Any) -> None:
    """Snapshots published while requests are answered: every reply is one
    whole snapshot (all nodes of one publish), never a mix of two."""
    port = free_base(2)
    n = 400
    frames = [groot2.encode_status((uid, code) for uid in range(1, n + 1)) for code in (1, 2, 3)]
    server = Groot2Server("<root/>", port, initial_status=frames[0]).start()
    stop = threading.Event()

    def publish() -> None:
        i = 0
        while not stop.is_set():
            server.publish(frames[i % 3])
            i += 1

    writer = threading.Thread(target=publish)
    writer.start()
    client = Groot2Client("127.0.0.1", port, context=ctx)
    try:
        seen = set()
        for _ in range(150):
            codes = {c for _, c in client.status()}
            assert len(codes) == 1
            seen |= codes
        assert len(seen) > 1  # the snapshots did change under the requests
    finally:
        stop.set()
        writer.join()
        client.close()
        server.close()


def test_an_ipv6_loopback_server_answers() -> None:
    port = free_base(2)
    try:
        server = Groot2Server("<root/>", port, host="::1").start()
    except groot2.MonitorError:
        pytest.skip("no IPv6 loopback here")
    with server, Groot2Client("::1", port) as client:
        assert client.tree_xml() == "<root/>"


def test_a_port_in_use_is_a_monitor_error() -> None:
    port = free_base(2)
    with socket.socket() as s:
        s.bind(("127.0.0.1", port + 1))  # the PUB port: the REP one is released again
        s.listen()
        with pytest.raises(groot2.MonitorError, match=f"port {port + 1} .* in use"):
            Groot2Server("<root/>", port).start()
    with Groot2Server("<root/>", port):  # free again: nothing was left bound
        pass


# -- the foraging robots' trees in BT.CPP --------------------------------------------------
def _team(robots: int = 2) -> tuple[Any, dict[str, Any]]:
    from mapfocus.lang.scenario import load_scenario
    from mapfocus.robot.team import Team, TeamOptions
    from mapfocus.sim.run import load_team_rules
    from mapfocus.sim.world import SimWorld

    sc = load_scenario(SCENARIO).with_overrides(robots=robots, items=2)
    rules = load_team_rules(sc)
    world = SimWorld(sc)
    return Team.build(rules, world, seed=1, options=TeamOptions.for_scenario(sc)), rules


_CUSTOM = ("MFRetry", "MFRepeat", "MFTimeout", "MFOneShot", "MFFailureIsRunning",
           "MFSuccessIsRunning", "MFRunningIsFailure", "MFRunningIsSuccess")


def _btcpp_ticks(xml: str, tree_id: str) -> None:
    """The XML parses in BT.CPP (its port-free copy, every node registered),
    builds and ticks."""
    f = bt.BehaviorTreeFactory()
    f.register_simple_stateful_action(btcpp.SCRIPTED, lambda n: bt.NodeStatus.RUNNING,
                                      lambda n: bt.NodeStatus.RUNNING, lambda n: None)
    f.register_simple_condition(btcpp.GATE, lambda n: bt.NodeStatus.FAILURE)
    for nid in (btcpp.CHILD, btcpp.JOIN, btcpp.OBSERVE, *_CUSTOM):
        f.register_simple_decorator(nid, lambda status, node: status)
    f.register_behavior_tree_from_text(btcpp.scripted_copy(xml))
    assert f.create_tree(tree_id).tick_exactly_once() == bt.NodeStatus.RUNNING


def test_the_served_xml_of_every_foraging_robot_parses_and_ticks_in_btcpp() -> None:
    from mapfocus.sim.monitor import robot_tree

    team, rules = _team()
    for rid, m in team.members.items():
        tree = robot_tree(m, rules[rid])
        root = ET.fromstring(tree.xml)
        assert root.get("BTCPP_format") == "4" and root.get("main_tree_to_execute") == rid
        uids = _uid_order(tree.xml)
        assert sorted(uids) == list(range(1, len(uids) + 1)) == sorted(u for u, _ in tree.nodes)
        # a SubTree node and its subtree's root show the same behaviour's status
        assert len({id(b) for _, b in tree.nodes}) < len(tree.nodes)
        _btcpp_ticks(tree.xml, rid)


# -- .btlog --------------------------------------------------------------------------------
def test_btlog_bytes_are_btcpps_file_logger_bytes(tmp_path: Path) -> None:
    """BT.CPP's FileLogger writes a tree's transitions; mapfocus's writer given
    the same XML, start time and transitions writes the very same bytes."""
    clock = [0]
    tree = _bt_tree(SPEC, clock)
    theirs = tmp_path / "bt.btlog"
    logger = bt.FileLogger(tree, str(theirs))
    for tick in range(len(SCRIPT)):
        clock[0] = tick
        tree.tick_exactly_once()
    # BT.CPP's writer thread writes what is queued every 10 ms; then its
    # destructor joins it.
    end, size = time.monotonic() + 5, -1
    while size != (size := theirs.stat().st_size) or size < 8200:  # until it stops growing
        assert time.monotonic() < end
        time.sleep(0.1)
    logger.flush()
    del logger
    log = read_btlog(theirs)
    assert log.xml.startswith('<root BTCPP_format="4">') and len(log.transitions) > 10
    assert {uid for _, uid, _ in log.transitions} <= set(_uid_order(log.xml))
    assert {st for _, _, st in log.transitions} <= {0, 1, 2, 3}
    assert abs(log.start_us / 1e6 - time.time()) < 600
    ours = tmp_path / "ours.btlog"
    with BtlogWriter(ours, log.xml, start_us=log.start_us) as writer:
        for us, uid, st in log.transitions:
            writer.record(us / 1e6, [(uid, st)])
    assert ours.read_bytes() == theirs.read_bytes()


def test_btlog_refuses_what_is_not_one(tmp_path: Path) -> None:
    with pytest.raises(BtlogError, match=r"must end in \.btlog"):
        BtlogWriter(tmp_path / "x.log", "<root/>")
    path = tmp_path / "x.btlog"
    with BtlogWriter(path, "<root/>") as w:
        w.record(1.0, [(1, 1)])
    data = path.read_bytes()
    for bad, why in [(b"hello", "not a Groot2"), (data[:-1], "whole number"),
                     (data[:30], "truncated")]:
        path.write_bytes(bad)
        with pytest.raises(BtlogError, match=why):
            read_btlog(path)


def _replay(transitions: list[tuple[int, int, int]], until_us: int) -> dict[int, int]:
    state: dict[int, int] = {}
    for us, uid, st in transitions:
        if us <= until_us:
            state[uid] = st
    return state


def test_a_runs_btlog_per_robot_matches_its_statuses(tmp_path: Path) -> None:
    from mapfocus.lang.scenario import load_scenario
    from mapfocus.sim.monitor import BtlogRecorder, robot_tree
    from mapfocus.sim.run import run_scenario

    seen: dict[str, list[tuple[float, dict[int, int]]]] = {}

    class Probe:
        """Reads every robot's statuses after each step, by itself."""

        def start(self, team: Any, rules: Any) -> None:
            self.trees = {rid: robot_tree(m, rules[rid]) for rid, m in team.members.items()}

        def step(self, t: float) -> None:
            for rid, tree in self.trees.items():
                seen.setdefault(rid, []).append(
                    (t, {uid: groot2.STATUS_CODES[b.status] for uid, b in tree.nodes}))

        def close(self) -> None:
            pass

    sc = load_scenario(SCENARIO).with_overrides(robots=3, seed=1)
    plain = run_scenario(sc, time_limit=15.0)
    result = run_scenario(sc, out_dir=tmp_path, time_limit=15.0,
                          observers=[BtlogRecorder(tmp_path), Probe()])
    assert result.trace_sha256 == plain.trace_sha256
    assert sorted(p.name for p in (tmp_path / "btlog").iterdir()) == [
        "r0.btlog", "r1.btlog", "r2.btlog"]
    for rid, steps in seen.items():
        log = read_btlog(tmp_path / "btlog" / f"{rid}.btlog")
        assert log.start_us == 0 and ET.fromstring(log.xml).get("main_tree_to_execute") == rid
        assert len({us for us, _, _ in log.transitions}) > 3
        for t, statuses in steps[::7] + steps[-1:]:
            replayed = _replay(log.transitions, round(t * 1e6))
            assert {u: replayed.get(u, 0) for u in statuses} == statuses, (rid, t)


def test_both_engines_write_the_same_btlogs(tmp_path: Path) -> None:
    from mapfocus.lang.scenario import load_scenario
    from mapfocus.sim.monitor import BtlogRecorder
    from mapfocus.sim.run import run_scenario

    sc = load_scenario(SCENARIO).with_overrides(robots=2, seed=3)
    for engine in ("fast", "reference"):
        run_scenario(sc, time_limit=6.0, engine=engine,
                     observers=[BtlogRecorder(tmp_path / engine)])
    for rid in ("r0", "r1"):
        fast, ref = (tmp_path / e / "btlog" / f"{rid}.btlog" for e in ("fast", "reference"))
        assert fast.read_bytes() == ref.read_bytes()
        assert read_btlog(fast).transitions


# -- the CLI -------------------------------------------------------------------------------
def _run_in_thread(argv: list[str]) -> tuple[threading.Thread, dict[str, Any]]:
    out: dict[str, Any] = {}

    def go() -> None:
        out["rc"] = main(argv)

    th = threading.Thread(target=go)
    th.start()
    return th, out


def _wait_for(client: Groot2Client, seconds: float = 20.0) -> None:
    end = time.monotonic() + seconds
    while True:
        try:
            client.status()
            return
        except groot2.MonitorError:
            if time.monotonic() > end:
                raise


def test_run_monitor_answers_every_robot_and_statuses_change(
        capsys: pytest.CaptureFixture[str]) -> None:
    """The Acceptance, sped up: ``run foraging --monitor BASE --pace 6
    --time-limit 30`` (5 s of wall time: enough for the requests below on a
    loaded machine; at 20 a busy machine saw some robots' first change only
    after the run had ended) answers tree and status requests for every robot while
    it runs, the statuses change, ``mapfocus monitor --once`` shows the team,
    and the run's trace is the one it has unwatched."""
    base = free_base(8)
    argv = ["run", SCENARIO, "--monitor", str(base), "--pace", "6", "--time-limit", "30",
            "--quiet", "--json"]
    th, out = _run_in_thread(argv)
    clients = [Groot2Client("127.0.0.1", base + 2 * k, timeout=3.0) for k in range(4)]
    try:
        _wait_for(clients[0])
        trees = [c.tree_xml() for c in clients]
        assert [ET.fromstring(x).get("main_tree_to_execute") for x in trees] == [
            "r0", "r1", "r2", "r3"]
        _btcpp_ticks(trees[0], "r0")  # what the server returns parses in BT.CPP
        assert main(["monitor", str(base), "--once"]) == 0  # finds the 4 robots itself
        buffers: list[set[bytes]] = [set() for _ in clients]
        # Sample every robot until each has shown two different status buffers
        # (each robot's tree changes a few times in the first seconds).
        while th.is_alive() and not all(len(seen) > 1 for seen in buffers):
            for c, seen, xml in zip(clients, buffers, trees, strict=True):
                try:
                    reply = c.request(RequestType.STATUS)[0]
                except groot2.MonitorError:  # the run ended under the request
                    th.join(30)
                    assert not th.is_alive()
                    break
                assert [u for u, _ in decode_status(reply)] == _uid_order(xml)
                seen.add(bytes(reply))
            time.sleep(0.05)
        assert all(len(seen) > 1 for seen in buffers), [len(s) for s in buffers]
    finally:
        th.join()
        for c in clients:
            c.close()
    assert out["rc"] == 0
    captured = capsys.readouterr()
    view = captured.out.split("\n{")[0] if "\n{" in captured.out else captured.out
    assert view.count("behaviour: ") == 4 and "4 robots" in view
    for k in range(4):
        assert f"robot r{k}: Groot2 on 127.0.0.1:{base + 2 * k} (publisher {base + 2 * k + 1})" \
            in captured.err
    monitored = json.loads(captured.out.strip().splitlines()[-1])
    assert main(["run", SCENARIO, "--time-limit", "30", "--quiet", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert monitored["trace_sha256"] == plain["trace_sha256"]
    assert monitored["delivered"] == plain["delivered"]


def test_the_servers_close_however_the_run_ends() -> None:
    """A run that fails mid-way (here: Ctrl-C in the 5th step) closes every
    server: the ports are free again."""
    from mapfocus.lang.scenario import load_scenario
    from mapfocus.sim.monitor import GrootMonitor
    from mapfocus.sim.run import run_scenario

    class Interrupt:
        def start(self, team: Any, rules: Any) -> None:
            self.steps = 0

        def step(self, t: float) -> None:
            self.steps += 1
            if self.steps == 5:
                raise KeyboardInterrupt

        def close(self) -> None:
            pass

    base = free_base(4)
    monitor = GrootMonitor(base)
    sc = load_scenario(SCENARIO).with_overrides(robots=2)
    with pytest.raises(KeyboardInterrupt):
        run_scenario(sc, time_limit=5.0, observers=[monitor, Interrupt()])
    assert monitor.servers == {}
    assert all(_free(base + i) for i in range(4))


def test_monitor_paces_at_one_simulated_second_per_second(
        capsys: pytest.CaptureFixture[str]) -> None:
    """--monitor alone paces at 1 (and --pace 1 is 1)."""
    base = free_base(4)
    wall = time.perf_counter()
    assert main(["run", SCENARIO, "--robots", "2", "--monitor", str(base), "--time-limit",
                 "1.5", "--quiet", "--json"]) == 0
    assert time.perf_counter() - wall >= 1.4
    wall = time.perf_counter()
    assert main(["run", SCENARIO, "--robots", "2", "--pace", "1", "--time-limit", "1",
                 "--quiet", "--json"]) == 0
    assert time.perf_counter() - wall >= 0.95


def test_run_btlog_writes_one_file_per_robot(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", SCENARIO, "--robots", "2", "--time-limit", "2", "--quiet", "--out",
                 str(tmp_path), "--btlog"]) == 0
    out = capsys.readouterr().out
    for rid in ("r0", "r1"):
        path = tmp_path / "btlog" / f"{rid}.btlog"
        assert f"wrote               {path}" in out
        assert read_btlog(path).transitions


@pytest.mark.parametrize(("argv", "code", "message"), [
    (["--monitor", "70000"], 2, "a base port is in [1, 65534]"),
    (["--monitor", "0"], 2, "a base port is in [1, 65534]"),
    (["--monitor", "x"], 2, "not an integer"),
    (["--monitor", "65530"], 2, "4 robots need ports 65530 to 65537"),
    (["--pace", "0"], 2, "must be a finite number > 0"),
    (["--pace", "nan"], 2, "must be a finite number > 0"),
    (["--pace", "-1"], 2, "must be a finite number > 0"),
    (["--btlog"], 2, "--btlog needs --out DIR"),
    (["--bind", "127.0.0.1"], 2, "--bind needs --monitor"),
    (["--monitor", "PORT", "--bind", ""], 2, "an address is needed"),
    (["--monitor", "PORT", "--bind", "300.1.1.1"], 1, "cannot listen on 300.1.1.1"),
])
def test_bad_monitor_flags_are_one_line(argv: list[str], code: int, message: str,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    argv = [str(free_base(8)) if a == "PORT" else a for a in argv]
    try:
        rc = main(["run", SCENARIO, "--time-limit", "1", "--quiet", *argv])
    except SystemExit as exc:
        rc = int(exc.code or 0)
    err = capsys.readouterr().err
    assert rc == code and message in err, err
    assert "Traceback" not in err and "internal error" not in err


def test_a_monitor_port_in_use_is_exit_1(capsys: pytest.CaptureFixture[str]) -> None:
    base = free_base(8)
    with socket.socket() as s:
        s.bind(("127.0.0.1", base + 4))  # robot r2's REP port
        s.listen()
        rc = main(["run", SCENARIO, "--monitor", str(base), "--time-limit", "1", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 1
    assert f"mapfocus: error: port {base + 4} on 127.0.0.1 is in use" in err
    assert len(err.strip().splitlines()) == 3  # r0 and r1 announced, then the error
    with socket.socket() as s:  # every port bound before the failure was released
        s.bind(("127.0.0.1", base))


def test_monitor_once_without_a_run_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    base = free_base(2)
    assert main(["monitor", str(base), "--once", "--timeout", "0.3"]) == 1
    err = capsys.readouterr().err
    assert err.strip() == (f"mapfocus: error: no Groot2 server answers at tcp://127.0.0.1:"
                           f"{base} (is 'mapfocus run --monitor' running?)")


def test_pacer_refuses_nonsense() -> None:
    from mapfocus.sim.monitor import Pacer

    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="pace"):
            Pacer(bad)

