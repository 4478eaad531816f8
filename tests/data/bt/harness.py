"""Run a tree tick by tick in one of the ways py_trees trees get ticked, and
record everything observable: statuses, leaf lifecycle calls, what visitors
saw (node and status at each yield), the tip and the feedback messages.

>>> import py_trees
>>> from scripted import Journal, ScriptedLeaf, parse_script
>>> journal = Journal()
>>> root = py_trees.composites.Selector("sel", False, [
...     ScriptedLeaf("a", parse_script("F S"), journal)])
>>> print(render(run(root, 2, journal, "visited")), end="")
tick 0  sel:FAILURE a:FAILURE
  calls    a.initialise() a.update()=FAILURE a.terminate(INVALID->FAILURE)
  visits   a:FAILURE sel:FAILURE
  tip      a
tick 1  sel:SUCCESS a:SUCCESS
  calls    a.initialise() a.update()=SUCCESS a.terminate(FAILURE->SUCCESS)
  visits   a:SUCCESS sel:SUCCESS
  tip      a
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import py_trees
from scripted import Journal

from mapfocus.bt import lean
from mapfocus.bt.build import status_line, walk

#: How a tree can be ticked: directly, or by a BehaviourTree with or without
#: visitors, plain or attached (lean fast paths).
MODES = ("tick_once", "tree", "visited", "attached", "attached_visited", "attached_full")


class Recorder(py_trees.visitors.VisitorBase):
    """Records each visited node with its status at the moment of the visit."""

    def __init__(self, full: bool = False) -> None:
        super().__init__(full=full)
        self.seen: list[str] = []

    def initialise(self) -> None:
        self.seen = []

    def run(self, behaviour: py_trees.behaviour.Behaviour) -> None:
        self.seen.append(f"{behaviour.name}:{behaviour.status.name}")


@dataclass
class TickRecord:
    statuses: str
    calls: list[str]
    visits: list[str] | None
    tip: str
    feedback: list[str]


def _ticker(root: py_trees.behaviour.Behaviour,
            mode: str) -> tuple[Callable[[], None], Recorder | None]:
    if mode == "tick_once":
        return root.tick_once, None
    attached = mode.startswith("attached")
    tree = lean.behaviour_tree(root) if attached else py_trees.trees.BehaviourTree(root)
    recorder = None
    if mode in ("visited", "attached_visited"):
        recorder = Recorder()
        tree.add_visitor(py_trees.visitors.SnapshotVisitor())
    elif mode == "attached_full":
        recorder = Recorder(full=True)
    if recorder is not None:
        tree.add_visitor(recorder)
    return tree.tick, recorder


def run(root: py_trees.behaviour.Behaviour, ticks: int, journal: Journal, mode: str,
        before_tick: Callable[[int], None] | None = None) -> list[TickRecord]:
    """Tick ``ticks`` times in ``mode`` (one of MODES) and record each tick."""
    tick, recorder = _ticker(root, mode)
    records = []
    for i in range(ticks):
        if before_tick is not None:
            before_tick(i)
        start = len(journal.calls)
        try:
            tick()
        except Exception as error:  # noqa: BLE001 - py_trees' own asserts are part of a trace
            # Some edits leave a tree py_trees itself refuses to tick (a memory
            # selector whose running child was removed asserts): the trace ends
            # there, and the other build must end the same way.
            records.append(TickRecord(statuses=f"raised {type(error).__name__}: {error}",
                                      calls=journal.calls[start:], visits=None, tip="-",
                                      feedback=[]))
            break
        tip = root.tip()
        records.append(TickRecord(
            statuses=status_line(root), calls=journal.calls[start:],
            visits=None if recorder is None else list(recorder.seen),
            tip="-" if tip is None else tip.name,
            feedback=[f"{n.name}={n.feedback_message!r}" for n in walk(root)
                      if n.feedback_message]))
    return records


def render(records: list[TickRecord], *, visits: bool = True) -> str:
    """One block per tick; ``visits=False`` leaves out what visitors saw."""
    lines = []
    for i, r in enumerate(records):
        lines.append(f"tick {i}  {r.statuses}")
        lines.append(f"  calls    {' '.join(r.calls)}".rstrip())
        if visits and r.visits is not None:
            lines.append(f"  visits   {' '.join(r.visits)}".rstrip())
        lines.append(f"  tip      {r.tip}")
        if r.feedback:
            lines.append(f"  feedback {' '.join(r.feedback)}")
    return "\n".join(lines) + "\n"
