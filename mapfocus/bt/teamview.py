"""The terminal team view of ``mapfocus monitor``: every robot of a running
``mapfocus run --monitor``, without the Groot2 GUI.

It speaks the same Groot2 protocol (:class:`~mapfocus.bt.groot2.Groot2Client`)
to robot k on port BASE + 2k: the tree once (FULLTREE, again whenever the
reply's tree id changes), the statuses at every refresh (STATUS). Each
robot is shown with its current behaviour -- the branch of its root that
is running or has just succeeded -- and that branch's nodes with their
statuses; the other branches are one line each.

Statuses are shown as one letter: ``R`` running, ``S`` success, ``F``
failure, ``.`` idle, ``-`` skipped; a node idle again after a status shows
that status in lower case (``s``: was SUCCESS), as Groot2 fades it.

>>> xml = '''<root BTCPP_format="4" main_tree_to_execute="T"><BehaviorTree ID="T">
...   <ReactiveFallback name="robot r0" _uid="1">
...     <ReactiveSequence name="GET" _uid="2"><Guard name="is GET?" _uid="3"/></ReactiveSequence>
...     <Idle name="idle" _uid="4"/></ReactiveFallback></BehaviorTree></root>'''
>>> tree = parse_tree(xml)
>>> view = RobotView("r0 (port 1667)", tree, {1: 1, 2: 1, 3: 2, 4: 0})
>>> view.behaviour
'GET'
>>> print(view.render())
r0 (port 1667)  behaviour: GET
  R robot r0
    R GET
      S is GET?
    . idle
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping

from mapfocus.bt.groot2 import IDLE_FROM, RUNNING, SUCCESS, Groot2Client, MonitorError

__all__ = ["STATUS_LETTERS", "RobotView", "TreeNode", "TreeShape", "WatchedRobot", "connect_team",
           "parse_tree", "status_letter", "team_snapshot", "watch"]

#: BT.CPP status code -> the letter shown.
STATUS_LETTERS = {0: ".", 1: "R", 2: "S", 3: "F", 4: "-"}


def status_letter(code: int) -> str:
    """The letter of a status buffer code (lower case: idle again after it).

    >>> status_letter(2), status_letter(12), status_letter(0)
    ('S', 's', '.')
    """
    if code > IDLE_FROM:
        return STATUS_LETTERS.get(code - IDLE_FROM, "?").lower()
    return STATUS_LETTERS.get(code, "?")


@dataclasses.dataclass
class TreeNode:
    """One node of a served tree: its uid, BT.CPP tag, name and children."""

    uid: int
    tag: str
    name: str
    children: list[TreeNode] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class TreeShape:
    """A served tree: the root of its main tree, subtrees inlined."""

    root: TreeNode | None


def parse_tree(xml: str) -> TreeShape:
    """The main tree of a FULLTREE reply, every ``SubTree`` node replaced by
    its subtree's root (found by ``_fullpath``, as BT.CPP writes instances,
    else by ``ID``; it has the SubTree's status).

    >>> shape = parse_tree('''<root BTCPP_format="4"><BehaviorTree ID="T" _fullpath="">
    ...   <Sequence name="top" _uid="1"><SubTree ID="H" _fullpath="H::2" _uid="2"/></Sequence>
    ...   </BehaviorTree><BehaviorTree ID="H" _fullpath="H::2">
    ...   <Inverter name="H" _uid="3"><Act name="a" _uid="4"/></Inverter></BehaviorTree></root>''')
    >>> [(n.uid, n.name) for n in shape.root.children], shape.root.children[0].children[0].name
    ([(3, 'H')], 'a')
    """
    doc = ET.fromstring(xml)
    trees = doc.findall("BehaviorTree")
    if not trees:
        return TreeShape(None)
    main_id = doc.get("main_tree_to_execute")
    main = next((t for t in trees if t.get("ID") == main_id), trees[0])
    by_path = {t.get("_fullpath"): t for t in trees if t.get("_fullpath")}
    by_id = {t.get("ID"): t for t in trees}

    def node(elem: ET.Element, depth: int) -> TreeNode:
        if elem.tag == "SubTree" and depth < 64:  # shown as its subtree's root (same status)
            inner = by_path.get(elem.get("_fullpath")) or by_id.get(elem.get("ID"))
            body = None if inner is None else next(iter(inner), None)
            if body is not None:
                return node(body, depth + 1)
        uid = int(elem.get("_uid", "0"))
        out = TreeNode(uid, elem.tag, elem.get("name") or elem.get("ID") or elem.tag)
        out.children = [node(k, depth + 1) for k in elem if "_uid" in k.attrib]
        return out

    first = next((e for e in main if e.tag != "TreeNodesModel"), None)
    return TreeShape(None if first is None else node(first, 0))


@dataclasses.dataclass
class RobotView:
    """One robot as the view shows it."""

    title: str
    tree: TreeShape
    status: Mapping[int, int]

    @property
    def behaviour(self) -> str:
        """The root's child that is running or has just succeeded ('-': none)."""
        active = self._active()
        return "-" if active is None else active.name

    def _active(self) -> TreeNode | None:
        root = self.tree.root
        if root is None:
            return None
        for child in root.children:
            if self.status.get(child.uid) in (RUNNING, SUCCESS):
                return child
        return None

    def render(self) -> str:
        lines = [f"{self.title}  behaviour: {self.behaviour}"]
        root, active = self.tree.root, self._active()
        if root is None:
            return lines[0] + " (empty tree)"
        lines.append(self._line(root, 1))
        for child in root.children:
            lines.extend(self._lines(child, 2) if child is active else [self._line(child, 2)])
        return "\n".join(lines)

    def _lines(self, node: TreeNode, depth: int) -> Iterator[str]:
        yield self._line(node, depth)
        for child in node.children:
            yield from self._lines(child, depth + 1)

    def _line(self, node: TreeNode, depth: int) -> str:
        return f"{'  ' * depth}{status_letter(self.status.get(node.uid, 0))} {node.name}"


def connect_team(host: str, base: int, robots: int | None, *,
                 timeout: float = 2.0) -> list[Groot2Client]:
    """Clients of robots 0..N-1 (ports BASE + 2k); without ``robots``, as many
    as answer in turn (the first must). :class:`MonitorError` if none answers."""
    clients: list[Groot2Client] = []
    count = robots if robots is not None else 1000
    for k in range(count):
        client = Groot2Client(host, base + 2 * k,
                              timeout=timeout if robots is not None or k == 0
                              else min(timeout, 0.5))
        try:
            client.status()
        except MonitorError:
            client.close()
            if robots is not None or k == 0:
                for c in clients:
                    c.close()
                raise
            break
        clients.append(client)
    return clients


class WatchedRobot:
    """A client with the tree it served last and that tree's id."""

    def __init__(self, client: Groot2Client) -> None:
        self.client = client
        self.tree_id = b""
        self.tree = TreeShape(None)

    def view(self) -> RobotView:
        status = dict(self.client.status())
        if self.client.last_header.tree_id != self.tree_id:  # a new tree: fetch it
            self.tree = parse_tree(self.client.tree_xml())
            self.tree_id = self.client.last_header.tree_id
        root = self.tree.root
        name = root.name if root is not None else "?"
        return RobotView(f"{name} (port {self.client.port})", self.tree, status)


def team_snapshot(robots: list[WatchedRobot]) -> str:
    """Every robot's view, one block each."""
    return "\n\n".join(r.view().render() for r in robots)


def watch(clients: list[Groot2Client]) -> list[WatchedRobot]:
    """The robots the view refreshes (one per client)."""
    return [WatchedRobot(c) for c in clients]
