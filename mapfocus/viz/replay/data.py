"""A run folder read, checked and indexed by time: what the replay page is served.

``mapfocus run --out DIR`` leaves ``DIR/trace.jsonl`` (a header, one ``step``
record per step, ``decision`` records whenever a robot's decision changes, a
``summary``; :mod:`mapfocus.sim.run`), ``DIR/focus.json`` (one robot's world
model and focused map at one instant) and the per-robot state log
(:mod:`mapfocus.sim.statelog`, when the run wrote one). :func:`load_run`
reads them into a :class:`RunData`; the live page builds the same object
record by record (:meth:`RunData.add`) while the run writes them.

Everything the page gets is checked here first, so a damaged file is one
located line (:class:`ReplayError`, ``FILE:LINE: damaged trace: ...``), never
a page that breaks halfway or a server error.

>>> run = RunData.empty()
>>> run.add({"type": "header", "arena": {"width": 4.0, "height": 4.0,
...          "home": [0, 0, 1, 1]}, "robots": [{"id": "r0"}]})
>>> run.add({"type": "step", "tick": 1, "t": 0.0, "delivered": 0, "events": [],
...          "robots": [["r0", 1.0, 2.0, 0.5, None, "GET-ITEM", 3, 1]], "items": []})
>>> run.add({"type": "step", "tick": 2, "t": 0.05, "delivered": 0, "events": [],
...          "robots": [["r0", 1.01, 2.0, 0.5, None, "GET-ITEM", 3, 1]], "items": []})
>>> run.index_at(0.04), run.index_at(1.0), run.index_at(-1.0)
(0, 1, 0)
"""

from __future__ import annotations

import bisect
import json
import math
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mapfocus.errors import MapFocusError
from mapfocus.sim.statelog import StateLogError
from mapfocus.viz.replay.statelog import open_state, state_from_log

__all__ = ["ReplayError", "RunData", "load_run"]


class ReplayError(MapFocusError):
    """A folder that cannot be replayed: missing, not a run's ``--out``
    folder, or a damaged file. The message is one line, located."""


@dataclass
class RunData:
    """A run as the page sees it: the header, the steps in time order (with
    their times, for :meth:`index_at`), every decision record, the summary
    once known, ``focus.json`` and the state log if any.

    ``add`` appends one trace record (the live run calls it from the
    simulation's thread while the server's threads read): steps are appended
    before their time, so a reader that takes ``len(times)`` first never
    sees a time without its step.
    """

    header: dict[str, Any] | None = None
    steps: list[dict[str, Any]] = field(default_factory=list)
    times: list[float] = field(default_factory=list)
    decisions: list[dict[str, Any]] = field(default_factory=list)
    summary: dict[str, Any] | None = None
    focus: dict[str, Any] | None = None
    #: The state log's reader (:func:`mapfocus.sim.statelog.load_state`), if any.
    state: Any = None
    #: Live: the latest state of each robot the page asked for (see :mod:`.live`).
    live_state: Callable[[str], dict[str, Any] | None] | None = None
    folder: Path | None = None
    live: bool = False
    #: Set when the run has ended (a replay: from the start).
    done: threading.Event = field(default_factory=threading.Event)
    #: Notified on every new record (the server's event streams wait on it).
    changed: threading.Condition = field(default_factory=threading.Condition)

    @classmethod
    def empty(cls, *, live: bool = False) -> RunData:
        """A run with nothing read yet (``live``: filled while it runs)."""
        return cls(live=live)

    # -- building ------------------------------------------------------------------------------
    def add(self, record: dict[str, Any], where: str = "trace record") -> None:
        """Append one trace record, checked (:class:`ReplayError` naming
        ``where`` if it is not one)."""
        kind = record.get("type")
        if self.header is None:
            if kind != "header":
                raise ReplayError(f"{where}: damaged trace: the first record is not the header")
            self.header = _check_header(record, where)
        elif kind == "step":
            step = _check_step(record, where)
            self.steps.append(step)
            self.times.append(step["t"])
        elif kind == "decision":
            self.decisions.append(_check_decision(record, where))
        elif kind == "summary":
            self.summary = record
        elif kind == "header":
            raise ReplayError(f"{where}: damaged trace: a second header")
        # other record types (later formats) are not drawn: skipped
        with self.changed:
            self.changed.notify_all()

    def finish(self) -> None:
        """The run has ended: wake every stream so it can say so."""
        self.done.set()
        with self.changed:
            self.changed.notify_all()

    # -- reading -------------------------------------------------------------------------------
    def index_at(self, t: float) -> int:
        """The step in force at time ``t``: the last one at or before it (the
        first if ``t`` is earlier; 0 with no steps)."""
        times = self.times
        return max(0, bisect.bisect_right(times, t + 1e-9) - 1)

    def info(self) -> dict[str, Any]:
        """What the page needs first: header, step count and time range, whether
        it is live and done, the summary, where robot states come from."""
        n = len(self.times)
        return {"header": self.header, "steps": n,
                "t0": self.times[0] if n else 0.0, "t1": self.times[n - 1] if n else 0.0,
                "live": self.live, "done": self.done.is_set(), "summary": self.summary,
                "decisions": len(self.decisions), "state_source": self.state_source()}

    def frames(self, start: int, stop: int | None = None) -> list[dict[str, Any]]:
        """Steps ``start`` to ``stop`` (excluded), as recorded."""
        n = len(self.times)
        return self.steps[max(0, start):n if stop is None else min(stop, n)]

    def state_source(self) -> str:
        """Where the state of a robot comes from: ``state log``, ``live``,
        ``focus.json`` (one robot, one instant) or ``none``."""
        if self.state is not None:
            return "state log"
        if self.live_state is not None and not self.done.is_set():
            return "live"
        return "focus.json" if self.focus is not None else "none"

    def state_at(self, robot: str, t: float) -> dict[str, Any]:
        """Robot ``robot``'s world model, focused map and tree at time ``t``,
        as ``{"robot", "t", "source", "world_model", "focused_map", "tree",
        "note"}``; the lists are empty (and ``note`` says why) when nothing
        recorded them."""
        out: dict[str, Any] = {"robot": robot, "t": None, "source": self.state_source(),
                               "world_model": [], "focused_map": [], "tree": None, "note": ""}
        if self.state is not None:
            out.update(state_from_log(self.state, robot, t))
        elif self.live_state is not None and not self.done.is_set():
            got = self.live_state(robot)
            if got is None:
                out["note"] = "asked for: it shows from the next step on"
            else:
                out.update(got)
        elif self.focus is not None and self.focus.get("robot") == robot:
            f = self.focus
            out.update({"t": f.get("t"), "world_model": f.get("world_model", []),
                        "focused_map": f.get("focused_map", []),
                        "note": f"focus.json: the only recorded instant (t = {f.get('t')} s)"})
        else:
            out["note"] = ("no state log in this run folder; focus.json holds robot "
                           f"{self.focus.get('robot')} only" if self.focus else
                           "no state log and no focus.json in this run folder")
        return out


def load_run(folder: str | Path) -> RunData:
    """Read the run folder ``folder`` (a ``mapfocus run --out`` folder).

    >>> load_run("/nonexistent/run")
    Traceback (most recent call last):
    ...
    mapfocus.viz.replay.data.ReplayError: /nonexistent/run: no such folder
    """
    path = Path(folder)
    if not path.exists():
        raise ReplayError(f"{path}: no such folder")
    if not path.is_dir():
        raise ReplayError(f"{path}: not a folder (a run's --out folder is expected)")
    trace = path / "trace.jsonl"
    if not trace.is_file():
        raise ReplayError(f"{path}: not a run folder: it has no trace.jsonl (write one with "
                          f"mapfocus run SCENARIO --out {path})")
    run = RunData.empty()
    run.folder = path
    try:
        with open(trace, encoding="utf-8") as f:
            _read_lines(run, trace, f)
    except UnicodeDecodeError:
        raise ReplayError(f"{trace}: damaged trace: not UTF-8 text") from None
    except OSError as exc:
        raise ReplayError(f"{trace}: cannot be read: {exc.strerror or exc}") from None
    if run.header is None:
        raise ReplayError(f"{trace}: damaged trace: it is empty")
    if not run.times:
        raise ReplayError(f"{trace}: damaged trace: it has no step")
    run.focus = _read_focus(path / "focus.json")
    try:
        run.state = open_state(path)
    except StateLogError as exc:  # like a damaged trace: one line, the file named
        raise ReplayError(f"damaged state log: {exc}") from None
    run.finish()
    return run


def _read_lines(run: RunData, trace: Path, lines: Iterable[str]) -> None:
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        where = f"{trace}:{number}"
        try:
            record = json.loads(line)
        except (json.JSONDecodeError, RecursionError):
            raise ReplayError(f"{where}: damaged trace: not a JSON record") from None
        if not isinstance(record, dict):
            raise ReplayError(f"{where}: damaged trace: a record is a JSON object")
        run.add(record, where)


def _read_focus(path: Path) -> dict[str, Any] | None:
    """``focus.json`` if it is there and readable (it is optional: a page
    without it shows no focused map, and says why)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("robot"), str):
        return None
    for key in ("world_model", "focused_map"):
        objs = data.get(key)
        if not isinstance(objs, list) or not all(
                isinstance(o, dict) and isinstance(o.get("id"), str) for o in objs):
            return None
    return data


# -- checks: what the page reads must be there, of the right kind ------------------------------
def _bad(where: str, what: str) -> ReplayError:
    return ReplayError(f"{where}: damaged trace: {what}")


def _num(v: Any, where: str, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise _bad(where, f"{what} is not a finite number")
    return float(v)


def _check_header(rec: dict[str, Any], where: str) -> dict[str, Any]:
    arena = rec.get("arena")
    if not isinstance(arena, dict):
        raise _bad(where, "the header has no arena")
    for key in ("width", "height"):
        if _num(arena.get(key), where, f"arena.{key}") <= 0:
            raise _bad(where, f"arena.{key} is not > 0")
    home = arena.get("home")
    if not isinstance(home, list) or len(home) != 4:
        raise _bad(where, "arena.home is not [x0, y0, x1, y1]")
    for v in home:
        _num(v, where, "arena.home")
    robots = rec.get("robots")
    if not isinstance(robots, list) or not all(
            isinstance(r, dict) and isinstance(r.get("id"), str) for r in robots):
        raise _bad(where, "the header's robots are not a list of {id, ...}")
    return rec


def _check_step(rec: dict[str, Any], where: str) -> dict[str, Any]:
    _num(rec.get("t"), where, "t")
    robots, items = rec.get("robots"), rec.get("items", [])
    if not isinstance(robots, list) or not isinstance(items, list):
        raise _bad(where, "a step's robots and items are lists")
    for row in robots:
        if not isinstance(row, list) or len(row) < 4 or not isinstance(row[0], str):
            raise _bad(where, "a robot row is [id, x, y, heading, ...]")
        for v in row[1:4]:
            _num(v, where, f"robot {row[0]}'s pose")
    for row in items:
        if not isinstance(row, list) or len(row) < 3 or not isinstance(row[0], str):
            raise _bad(where, "an item row is [id, x, y, holder]")
        for v in row[1:3]:
            _num(v, where, f"item {row[0]}'s position")
    for key in ("events", "stopped"):
        values = rec.get(key, [])
        if not isinstance(values, list) or not all(isinstance(e, str) for e in values):
            raise _bad(where, f"a step's {key} are a list of strings")
    return rec


def _check_decision(rec: dict[str, Any], where: str) -> dict[str, Any]:
    _num(rec.get("t"), where, "a decision's t")
    if not isinstance(rec.get("robot"), str):
        raise _bad(where, "a decision names no robot")
    return rec
