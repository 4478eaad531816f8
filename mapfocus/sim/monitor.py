"""Watching a run: a Groot2 server per robot, .btlog files, pacing.

Each of these is a :class:`~mapfocus.sim.run.RunObserver` handed to
:func:`~mapfocus.sim.run.run_scenario` (``mapfocus run --monitor``,
``--btlog``, ``--pace``). An observer only reads the team after each step:
it never touches the trace, the random generators or the world, so a
watched run gives the same trace (and SHA-256) as an unwatched one.

* :class:`GrootMonitor` -- robot k (in the team's id order) is served over
  the Groot2 protocol (:mod:`mapfocus.bt.groot2`) on ports BASE + 2k (REP)
  and BASE + 2k + 1 (PUB), bound to 127.0.0.1 unless told otherwise.
* :class:`BtlogRecorder` -- one ``.btlog`` per robot (``DIR/btlog/r0.btlog``),
  times in simulated time (:mod:`mapfocus.bt.btlog`).
* :class:`Pacer` -- X simulated seconds per wall second, so a person can watch.

:func:`robot_tree` gives a robot's tree as BT.CPP XML with a ``_uid`` on
every node, and the py_trees behaviour each uid shows, in the status
buffer's order (the XML's document order, as BT.CPP's publisher fills it).
"""

from __future__ import annotations

import dataclasses
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from py_trees.behaviour import Behaviour

from mapfocus.bt.btcpp import tree_xml_with_uids, uid_positions
from mapfocus.bt.build import walk
from mapfocus.lang.plugins import Plugins
from mapfocus.lang.rules import RuleSet
from mapfocus.lang.treespec import count_nodes
from mapfocus.robot.compiler import robot_spec
from mapfocus.robot.team import Member, Team

if TYPE_CHECKING:
    from mapfocus.bt.btlog import BtlogWriter
    from mapfocus.bt.groot2 import Groot2Server, StatusTracker
    from mapfocus.sim.world import SimWorld

__all__ = ["BtlogRecorder", "GrootMonitor", "Pacer", "RobotTree", "robot_tree"]


@dataclasses.dataclass
class RobotTree:
    """One robot's tree for Groot2: the XML, its main tree's ID and, in the
    status buffer's order, each uid and the py_trees behaviour whose status
    it shows."""

    robot_id: str
    xml: str
    main_id: str
    nodes: list[tuple[int, Behaviour]]


def robot_tree(member: Member, rules: RuleSet, *, plugins: Plugins | None = None) -> RobotTree:
    """``member``'s compiled tree as BT.CPP XML with uids (see the module doc).

    The XML is :func:`mapfocus.bt.btcpp.tree_xml_with_uids` of the robot's
    spec (:func:`~mapfocus.robot.compiler.robot_spec`), its main tree's ID
    the robot's id; every HLB is a SubTree instance, whose SubTree node
    shows the status of the HLB's root (as a BT.CPP SubTree returns its
    root's).
    """
    rid = member.ctx.robot_id
    actions = (plugins or Plugins.default()).actions
    tree_spec = robot_spec(rules, rid, actions=actions)
    xml, _ = tree_xml_with_uids(tree_spec, rid, actions=actions)
    # The brain was built from this very spec (compile_robot): one behaviour
    # per spec node, in the same pre-order.
    behaviours = list(walk(member.brain.tree.root))
    if len(behaviours) != count_nodes(tree_spec):
        raise RuntimeError(f"robot {rid}: its tree has {len(behaviours)} behaviours, its "
                           f"spec {count_nodes(tree_spec)} nodes; they cannot be paired")
    positions = uid_positions(tree_spec)
    order = [int(e.attrib["_uid"]) for e in ET.fromstring(xml).iter() if "_uid" in e.attrib]
    return RobotTree(rid, xml, rid, [(uid, behaviours[positions[uid - 1]]) for uid in order])


class _Watched:
    """Each robot's tree and its own status tracker (one per observer: each
    sees every change since its own last step)."""

    def __init__(self, team: Team[SimWorld], rules: Mapping[str, RuleSet]) -> None:
        from mapfocus.bt.groot2 import StatusTracker

        self.trees = {rid: robot_tree(m, rules[rid]) for rid, m in team.members.items()}
        self.trackers: dict[str, StatusTracker] = {
            rid: StatusTracker(t.nodes) for rid, t in self.trees.items()}


class GrootMonitor:
    """Serve every robot's tree over the Groot2 protocol while the run steps.

    ``notice(text)`` is told each robot's ports once they are bound.
    A port in use, or an address that cannot be bound, is a
    :class:`~mapfocus.bt.groot2.MonitorError` from :meth:`start` (the ports
    already bound are released).
    """

    def __init__(self, base: int, *, host: str = "127.0.0.1",
                 notice: Callable[[str], None] | None = None) -> None:
        self.base, self.host, self.notice = base, host, notice
        self.servers: dict[str, Groot2Server] = {}
        self._team: Team[SimWorld] | None = None
        self._watched: _Watched | None = None
        self._context: Any = None

    def ports(self, k: int) -> tuple[int, int]:
        """Robot k's two ports (REP, PUB)."""
        return self.base + 2 * k, self.base + 2 * k + 1

    def start(self, team: Team[SimWorld], rules: Mapping[str, RuleSet]) -> None:
        from mapfocus.bt.groot2 import Groot2Server, new_context, tree_uuid

        self._team, self._watched = team, _Watched(team, rules)
        self._context = new_context()
        try:
            for k, rid in enumerate(team.members):
                tree, tracker = self._watched.trees[rid], self._watched.trackers[rid]
                port, pub = self.ports(k)
                self.servers[rid] = Groot2Server(
                    tree.xml, port, host=self.host, tree_id=tree_uuid(tree.xml, rid),
                    board_name=tree.main_id, initial_status=tracker.buffer,
                    context=self._context).start()
                if self.notice is not None:
                    self.notice(f"robot {rid}: Groot2 on {self.host}:{port} (publisher {pub})")
            if self.notice is not None and self.servers:
                self.notice(f"watch in Groot2 (Connect, port {self.base} for robot "
                            f"{next(iter(self.servers))}, ...) or in this terminal: "
                            f"mapfocus monitor {self.base}")
        except BaseException:
            self.close()
            raise

    def step(self, t: float) -> None:
        assert self._team is not None and self._watched is not None
        members, trackers = self._team.members, self._watched.trackers
        for rid, server in self.servers.items():
            tracker = trackers[rid]
            changed = tracker.update()
            m = members[rid]
            server.publish(tracker.buffer, changed,
                           {"decision": m.brain.cell.key, **m.ctx.variables})

    def close(self) -> None:
        for server in self.servers.values():
            server.close()
        self.servers.clear()
        if self._context is not None:
            self._context.term()
            self._context = None


class BtlogRecorder:
    """Write ``DIR/btlog/<robot>.btlog`` for every robot, fed after each step."""

    def __init__(self, out_dir: str | Path) -> None:
        self.folder = Path(out_dir) / "btlog"
        self.writers: dict[str, BtlogWriter] = {}
        self._watched: _Watched | None = None

    @property
    def files(self) -> list[str]:
        return [str(w.path) for w in self.writers.values()]

    def start(self, team: Team[SimWorld], rules: Mapping[str, RuleSet]) -> None:
        from mapfocus.bt.btlog import BtlogWriter

        self._watched = _Watched(team, rules)
        self.folder.mkdir(parents=True, exist_ok=True)
        try:
            for rid, tree in self._watched.trees.items():
                self.writers[rid] = BtlogWriter(self.folder / f"{rid}.btlog", tree.xml)
        except BaseException:  # a file that cannot be written: close those opened
            self.close()
            raise

    def step(self, t: float) -> None:
        assert self._watched is not None
        trackers = self._watched.trackers
        for rid, writer in self.writers.items():
            writer.record(t, trackers[rid].update())

    def close(self) -> None:
        for writer in self.writers.values():
            writer.close()


class Pacer:
    """Hold the run to ``pace`` simulated seconds per wall second (a run that
    cannot keep up is simply slower)."""

    def __init__(self, pace: float) -> None:
        if not pace > 0 or pace == float("inf"):
            raise ValueError(f"pace must be a finite number > 0, not {pace!r}")
        self.pace = pace
        self._world: SimWorld | None = None
        self._origin = (0.0, 0.0)

    def start(self, team: Team[SimWorld], rules: Mapping[str, RuleSet]) -> None:
        self._world = team.world
        self._origin = (time.perf_counter(), team.world.now)

    def step(self, t: float) -> None:
        assert self._world is not None
        wall0, sim0 = self._origin
        delay = wall0 + (self._world.now - sim0) / self.pace - time.perf_counter()
        if delay > 0:
            time.sleep(delay)

    def close(self) -> None:
        pass
