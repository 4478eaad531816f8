"""The replay page while the run steps: ``mapfocus run --live``.

:class:`LiveFeed` is a :class:`~mapfocus.sim.run.RunObserver` with a
``trace_line`` method: :func:`~mapfocus.sim.run.run_scenario` hands it every
trace line as it writes it (the same lines as ``trace.jsonl``, read back
into a :class:`~mapfocus.viz.replay.data.RunData`), and the
:class:`~mapfocus.viz.replay.server.ReplayServer` pushes them to the page
as server-sent events. Like every observer it only reads: the trace and its
SHA-256 are the same watched live or not.

The page asks for its chosen robot's world model, focused map and tree
(``/api/state``); the server's threads never touch the team (the
simulation's thread is changing it): they name the robot, and the next
:meth:`LiveFeed.step`, in the simulation's thread, copies that robot's state
(at most every :data:`STATE_EVERY` simulated seconds) for them to read.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from mapfocus.bt.status import BTCPP_CODES, BTCPP_NAMES
from mapfocus.lang.rules import RuleSet
from mapfocus.sim.run import focus_snapshot
from mapfocus.viz.replay.data import RunData
from mapfocus.viz.replay.statelog import tree_from_xml

if TYPE_CHECKING:
    from mapfocus.robot.team import Team
    from mapfocus.sim.monitor import RobotTree
    from mapfocus.sim.world import SimWorld

__all__ = ["STATE_EVERY", "LiveFeed", "LivePage"]

#: Simulated seconds between two copies of an asked-for robot's state.
STATE_EVERY = 0.25
#: Wall seconds a robot stays asked for after the page last asked.
WANTED_FOR = 10.0
_NAMES = {s: BTCPP_NAMES[code] for s, code in BTCPP_CODES.items()}


class LiveFeed:
    """Feed ``run`` (a live :class:`RunData`) from a running simulation."""

    def __init__(self, run: RunData) -> None:
        self.run = run
        run.live = True
        run.live_state = self.state
        self._team: Team[SimWorld] | None = None
        self._trees: dict[str, RobotTree] = {}
        self._rules: Mapping[str, RuleSet] = {}
        self._lock = threading.Lock()
        self._wanted: dict[str, float] = {}  # robot -> wall time last asked
        self._latest: dict[str, dict[str, Any]] = {}
        self._last_copy: dict[str, float] = {}

    # -- the observer (the simulation's thread) -----------------------------------------------
    def start(self, team: Team[SimWorld], rules: Mapping[str, RuleSet]) -> None:
        self._team, self._rules = team, rules

    def trace_line(self, line: str) -> None:
        self.run.add(json.loads(line))

    def step(self, t: float) -> None:
        team = self._team
        assert team is not None
        with self._lock:
            now = time.monotonic()
            wanted = [r for r, at in self._wanted.items() if now - at < WANTED_FOR]
        for rid in wanted:
            if team.world.now - self._last_copy.get(rid, -1e9) < STATE_EVERY - 1e-9:
                continue
            self._last_copy[rid] = team.world.now
            state = self._copy(team, rid, t)
            with self._lock:
                self._latest[rid] = state

    def close(self) -> None:
        self.run.finish()

    # -- what the server's threads call -------------------------------------------------------
    def state(self, robot: str) -> dict[str, Any] | None:
        """The last copy of ``robot``'s state (None before the first); asks
        for the next ones."""
        with self._lock:
            self._wanted[robot] = time.monotonic()
            return self._latest.get(robot)

    def _copy(self, team: Team[SimWorld], rid: str, t: float) -> dict[str, Any]:
        """``rid``'s state after the step whose trees ticked at ``t`` (the
        time the trace and the state log give that state)."""
        snap = focus_snapshot(team, rid)
        tree = self._trees.get(rid)
        if tree is None:
            from mapfocus.sim.monitor import robot_tree

            tree = self._trees[rid] = robot_tree(team.members[rid], self._rules[rid])
        statuses = {uid: _NAMES.get(node.status, "IDLE") for uid, node in tree.nodes}
        return {"t": t, "world_model": snap["world_model"],
                "focused_map": snap["focused_map"], "tree": tree_from_xml(tree.xml, statuses),
                "note": "live: the state now"}


class LivePage:
    """The live page of ``mapfocus run --live``: a :class:`LiveFeed` (pass
    :attr:`feed` to the run's observers) and its server, started at once (a
    port in use is a :class:`~mapfocus.viz.replay.data.ReplayError` before
    any simulation). When the run is over, :meth:`finished` turns the page
    into the replay of the finished run (with its state log, if the run
    wrote a folder)."""

    def __init__(self, *, host: str = "127.0.0.1", port: int = 8765) -> None:
        from mapfocus.viz.replay.server import ReplayServer

        self.run = RunData.empty(live=True)
        self.feed = LiveFeed(self.run)
        self.server = ReplayServer(self.run, host=host, port=port).start()

    @property
    def url(self) -> str:
        return self.server.url

    def finished(self, summary: dict[str, Any], out_dir: str | None) -> None:
        """The run has ended with ``summary``; serve the whole of it from now on."""
        from mapfocus.viz.replay.data import ReplayError, load_run

        self.run.summary = summary
        self.run.finish()
        if out_dir is None:
            return
        try:
            full = load_run(out_dir)
        except ReplayError:  # the live copy stays: it holds the same steps
            return
        full.live, full.summary = True, summary
        self.server.run = self.server.httpd.run = full

    def serve_until_interrupted(self) -> None:
        """Keep serving until Ctrl-C."""
        try:
            while True:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass

    def close(self) -> None:
        self.server.close()
