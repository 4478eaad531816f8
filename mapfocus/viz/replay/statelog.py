"""The replay's view of the per-robot state log (:mod:`mapfocus.sim.statelog`).

The state log is written by ``mapfocus run --out`` beside ``trace.jsonl``;
this module opens it when a run folder has one and turns what its reader
gives at a time into what the page draws: objects as ``{"id", "type", "x",
"y", "attributes"}`` (``x``/``y`` null for EveryWhere, as in ``focus.json``)
and the tree as nested ``{"name", "tag", "uid", "status", "children"}``.
A folder without one (an older run) replays without it: the page then
shows ``focus.json`` for its one robot and instant.

>>> tree_from_xml('<root><BehaviorTree ID="r0"><Sequence _uid="1" name="s">'
...               '<Action _uid="2" name="go"/></Sequence></BehaviorTree></root>',
...               {1: "RUNNING", 2: "SUCCESS"})
{'name': 's', 'tag': 'Sequence', 'uid': 1, 'status': 'RUNNING', 'children': [{'name': 'go', \
'tag': 'Action', 'uid': 2, 'status': 'SUCCESS', 'children': []}]}
"""

from __future__ import annotations

import bisect
import threading
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mapfocus.bt.status import BTCPP_NAMES
from mapfocus.sim.statelog import STATE_FILE, StateLog, load_state

__all__ = ["STATUS_NAMES", "open_state", "state_from_log", "tree_from_xml"]


#: BehaviorTree.CPP's status codes, as the state log writes them.
STATUS_NAMES = BTCPP_NAMES
# StateLog.at moves a cursor per robot: the server's threads take turns.
_LOCK = threading.Lock()


def open_state(folder: Path) -> StateLog | None:
    """The state log of ``folder`` (:func:`mapfocus.sim.statelog.load_state`),
    or None if it has none. A log that is there but damaged is a
    :class:`~mapfocus.sim.statelog.StateLogError`."""
    if not (folder / STATE_FILE).exists():
        return None
    return load_state(folder)


def state_from_log(log: StateLog, robot: str, t: float) -> dict[str, Any]:
    """What the state log says of ``robot`` at ``t``, in the page's shape
    (``t`` is then the time of the last record at or before it)."""
    with _LOCK:
        view = log.at(robot, t)
        xml = log.tree_xml(robot)
    times = log.times()
    when = times[max(0, bisect.bisect_right(times, t + 1e-9) - 1)] if times else None
    statuses = {uid: STATUS_NAMES.get(code, "IDLE") for uid, code in view.statuses.items()}
    return {"t": when, "world_model": view.world_model, "focused_map": view.focused_map,
            "tree": tree_from_xml(xml, statuses), "note": ""}


def tree_from_xml(xml: str, statuses: Mapping[int, str]) -> dict[str, Any] | None:
    """The first tree of a BT.CPP XML with ``_uid`` attributes, nested, each
    node with its status (``IDLE`` when ``statuses`` has none for its uid)."""
    root = ET.fromstring(xml)
    tree = root if root.tag == "BehaviorTree" else root.find("BehaviorTree")
    if tree is None or len(tree) == 0:
        return None
    return _node(tree[0], statuses)


def _node(e: ET.Element, statuses: Mapping[int, str]) -> dict[str, Any]:
    uid = int(e.attrib["_uid"]) if "_uid" in e.attrib else None
    return {"name": e.attrib.get("name", e.attrib.get("ID", e.tag)), "tag": e.tag, "uid": uid,
            "status": statuses.get(uid, "IDLE") if uid is not None else "IDLE",
            "children": [_node(c, statuses) for c in e]}
