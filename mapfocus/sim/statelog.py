"""The per-robot state log: what every robot knew and did, step by step.

``trace.jsonl`` holds poses, behaviours and map *sizes*; a replay needs the
maps themselves and the trees' node statuses. ``mapfocus run --out DIR``
writes them to ``DIR/state.jsonl.gz`` (:class:`StateLogger`, a
:class:`~mapfocus.sim.run.RunObserver`: the trace and its SHA-256 are the
same with or without it) and :func:`load_state` reads them back, so that
``StateLog.at(robot, t)`` is robot ``robot``'s world model, focused map and
node statuses at simulated time ``t``.

The record format
    One JSON object per line (sorted keys, no spaces), gzip-compressed (a
    tenth of the plain size: most lines are small position changes; the
    gzip header has no time or name, so equal runs give equal bytes;
    :func:`load_state` also reads a plain, uncompressed file). Objects are written
    ``[type, x, y]`` or ``[type, x, y, {attributes}]``, keyed by object id;
    ``x``, ``y`` are rounded to 1 mm (``null`` for an object at EveryWhere;
    z is left out: the arena is flat) and every float attribute to 1e-3
    (headings: 1e-3 rad); a value that is not plain JSON is written as its
    ``str``. Node statuses are BehaviorTree.CPP's codes (IDLE 0, RUNNING 1,
    SUCCESS 2, FAILURE 3; py_trees' INVALID is IDLE) of the nodes of the
    robot's tree XML, by ``_uid``.

    * ``{"type": "header", "format": "mapfocus-state", "version": 1,
      "scenario", "seed", "dt", "keyframe_every": 10.0, "precision":
      {"xy": 0.001, "float": 0.001}, "robots": {ID: {"xml": BT.CPP XML with
      a _uid on every node, "uids": [uid, ...]}}}`` -- first line; ``uids``
      in the status buffer's order (the XML's document order).
    * ``{"type": "key", "t": T, "robots": {ID: {"wm": {OID: OBJ}, "fm":
      {OID: OBJ or 0}, "st": [code, ...]}}}`` -- a keyframe: every robot's
      full state at ``T`` (``st`` in ``uids`` order). After the first step
      and then after the first step ``keyframe_every`` simulated seconds
      or more after the last, so a reader seeks to the last keyframe at or
      before a time and applies the deltas after it.
    * ``{"type": "delta", "t": T, "robots": {ID: {"wm": {"set": {OID: OBJ},
      "del": [OID, ...]}, "fm": {...the same...}, "st": [uid, code, uid,
      code, ...]}}}`` -- after a step at ``T`` (the time its trees ticked,
      as in the trace), what changed: objects added or changed (``set``),
      removed (``del``), nodes whose status changed; a robot, part or key
      with no change is left out, and a step with no change at all writes
      no line.
    * ``{"type": "end", "t": T}`` -- last line: the time of the run's last
      step (absent if the run was killed).

    In ``fm``, ``0`` stands for "the same as this robot's world-model
    object of that id, as of this record" (the focused map is a filtered
    copy of the world model, so this is most of it).

The state at ``t`` is the keyframe's state with every later delta up to
``t`` applied. 10 robots foraging for 1200 s write 3.3 MB (37 MB unzipped;
docs/foxglove.md has the measurements).

>>> import tempfile
>>> from mapfocus.lang.scenario import load_scenario
>>> from mapfocus.sim.run import run_scenario
>>> sc = load_scenario("scenarios/foraging.yaml").with_overrides(robots=2, items=1)
>>> d = tempfile.mkdtemp()
>>> _ = run_scenario(sc, time_limit=2.0, observers=[StateLogger(d)])
>>> log = load_state(d)
>>> log.robots, log.end
(['r0', 'r1'], 1.95)
>>> view = log.at("r0", 1.0)
>>> {o["id"] for o in view.focused_map} <= {o["id"] for o in view.world_model}
True
>>> set(view.statuses.values()) <= {0, 1, 2, 3}
True
"""

from __future__ import annotations

import bisect
import gzip
import io
import json
import math
import threading
import zlib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, NamedTuple, Protocol

from py_trees.behaviour import Behaviour
from py_trees.common import Status

from mapfocus.bt.status import BTCPP_CODES
from mapfocus.errors import HistoryTruncatedError, MapFocusError
from mapfocus.lang.rules import RuleSet
from mapfocus.model.space import Point
from mapfocus.model.worldmodel import Change, Snapshot
from mapfocus.model.worldobject import WorldObject

if TYPE_CHECKING:
    from mapfocus.robot.team import Member, Team
    from mapfocus.sim.world import SimWorld

__all__ = ["FORMAT", "KEYFRAME_EVERY", "STATE_FILE", "RobotMaps", "RobotView", "StateLog",
           "StateLogError", "StateLogger", "StateRecorder", "apply_record", "encode_object",
           "iter_records", "load_state", "object_dict"]

#: The file ``run --out DIR`` writes, in DIR.
STATE_FILE = "state.jsonl.gz"
#: The header's ``format``; the version is the header's ``version``.
FORMAT = "mapfocus-state"
VERSION = 1
#: Simulated seconds between two keyframes (by default).
KEYFRAME_EVERY = 10.0
#: Decimal places kept: positions (1 mm) and every other float (1e-3).
XY_DIGITS = 3
FLOAT_DIGITS = 3

# py_trees -> BehaviorTree.CPP's NodeStatus: the one table (bt.status, no zmq).
_CODES = BTCPP_CODES


class StateLogError(MapFocusError):
    """A state log that cannot be read (missing, or not a state log)."""


# -- objects ------------------------------------------------------------------------------
def _plain(v: Any) -> Any:
    """``v`` as plain, compact JSON: floats to 1e-3, non-finite ones and
    anything else not JSON as its ``str``."""
    if isinstance(v, float):
        return round(v, FLOAT_DIGITS) if math.isfinite(v) else str(v)
    if isinstance(v, str | int | bool) or v is None:
        return v
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    return str(v)


def encode_object(obj: WorldObject) -> list[Any]:
    """One world object as the state log writes it.

    >>> encode_object(WorldObject("i1", "item", Point(1.23456, 2.0), {"held_by": None}))
    ['item', 1.235, 2.0, {'held_by': None}]
    >>> encode_object(WorldObject("help", "communication"))
    ['communication', None, None]
    """
    loc = obj.location
    if isinstance(loc, Point):
        row: list[Any] = [obj.type, round(loc.x, XY_DIGITS), round(loc.y, XY_DIGITS)]
    else:
        row = [obj.type, None, None]
    if obj.attributes:
        row.append({k: _plain(v) for k, v in sorted(obj.attributes.items())})
    return row


def object_dict(oid: str, row: list[Any]) -> dict[str, Any]:
    """An encoded object as :func:`mapfocus.sim.run.focus_snapshot` shows one
    (``id``, ``type``, ``x``, ``y``, ``attributes``).

    >>> object_dict("i1", ["item", 1.0, 2.0])
    {'id': 'i1', 'type': 'item', 'x': 1.0, 'y': 2.0, 'attributes': {}}
    """
    return {"id": oid, "type": row[0], "x": row[1], "y": row[2],
            "attributes": dict(row[3]) if len(row) > 3 else {}}


def _line(record: Mapping[str, Any]) -> str:
    return json.dumps(record, sort_keys=True, separators=(",", ":"), allow_nan=False)


# -- writing ------------------------------------------------------------------------------
class _Changing(Protocol):
    """A world model's view or a focused map: what :class:`_MapState` reads."""

    @property
    def version(self) -> int: ...

    def snapshot(self) -> Snapshot: ...

    def changes_since(self, version: int) -> Sequence[Change]: ...


class _MapState:
    """One map's last written state: the objects (to skip unchanged ones by
    identity) and their encodings (to skip ones whose change rounds away).

    It reads the map's change log, not the map: a step changes a few
    objects of dozens (O(changes), not O(objects); the whole map is read
    only the first time and if the log no longer reaches back).
    """

    __slots__ = ("enc", "objs", "version")

    def __init__(self) -> None:
        self.version = -1
        self.objs: dict[str, WorldObject] = {}
        self.enc: dict[str, list[Any]] = {}

    def diff(self, source: _Changing) -> tuple[dict[str, list[Any]], list[str]] | None:
        """What changed since the last call (set, removed), or None if nothing."""
        version = source.version
        if version == self.version:
            return None
        touched: dict[str, WorldObject | None] | None = None
        if self.version >= 0:
            try:
                touched = {c.obj.id: None if c.kind == "delete" else c.obj
                           for c in source.changes_since(self.version)}
            except HistoryTruncatedError:
                touched = None
        if touched is None:  # the whole map: every object, and those gone
            snapshot = source.snapshot()
            touched = dict.fromkeys((oid for oid in self.objs if oid not in snapshot), None)
            touched.update(snapshot.items())
        self.version = version
        return self._apply(touched)

    def _apply(self, touched: Mapping[str, WorldObject | None]
               ) -> tuple[dict[str, list[Any]], list[str]] | None:
        objs, enc = self.objs, self.enc
        changed: dict[str, list[Any]] = {}
        removed: list[str] = []
        for oid, obj in touched.items():
            if obj is None:
                if oid in objs:
                    del objs[oid], enc[oid]
                    removed.append(oid)
                continue
            if objs.get(oid) is obj:
                continue
            objs[oid] = obj
            row = encode_object(obj)
            if enc.get(oid) != row:
                enc[oid] = row
                changed[oid] = row
        return (changed, sorted(removed)) if changed or removed else None


class _RobotState:
    """What the logger last wrote of one robot."""

    def __init__(self, member: Member, nodes: list[tuple[int, Behaviour]]) -> None:
        self.member = member
        self.uids = [uid for uid, _ in nodes]
        self.nodes = [node for _, node in nodes]
        self.seen: Sequence[Status | None] = [None] * len(nodes)
        self.codes = [0] * len(nodes)
        self.wm, self.fm = _MapState(), _MapState()

    def statuses(self) -> list[int]:
        """The (uid, code) pairs, flattened, of the nodes whose status changed."""
        now = [node.status for node in self.nodes]
        if now == self.seen:  # most ticks: one comparison (by identity) per node
            return []
        out: list[int] = []
        codes = self.codes
        for i, (status, was) in enumerate(zip(now, self.seen, strict=True)):
            if status is not was:
                code = _CODES[status]
                if code != codes[i]:
                    codes[i] = code
                    out += (self.uids[i], code)
        self.seen = now
        return out

    def delta(self) -> dict[str, Any]:
        """This robot's part of a delta record (empty if nothing changed)."""
        m = self.member
        part: dict[str, Any] = {}
        wm = self.wm.diff(m.modeler.view)
        if wm is not None:
            part["wm"] = _map_part(*wm)
        fm = self.fm.diff(m.ctx.focused_map)
        if fm is not None:
            part["fm"] = _map_part(self._shared(fm[0]), fm[1])
        st = self.statuses()
        if st:
            part["st"] = st
        return part

    def _shared(self, rows: dict[str, list[Any]]) -> dict[str, Any]:
        """Focused-map rows, with 0 for those equal to the world model's."""
        wm = self.wm.enc
        return {oid: 0 if wm.get(oid) == row else row for oid, row in rows.items()}

    def keyframe(self) -> dict[str, Any]:
        return {"wm": dict(self.wm.enc), "fm": self._shared(self.fm.enc), "st": list(self.codes)}


def _map_part(changed: dict[str, Any], removed: list[str]) -> dict[str, Any]:
    part: dict[str, Any] = {}
    if changed:
        part["set"] = changed
    if removed:
        part["del"] = removed
    return part


class StateRecorder:
    """The state log's records of a running team, one call per step (what
    :class:`StateLogger` writes; :mod:`mapfocus.sim.mcaplog` turns the same
    records into MCAP messages). ``keyframe_every`` is the simulated time
    between two keyframes."""

    def __init__(self, *, keyframe_every: float = KEYFRAME_EVERY) -> None:
        if not keyframe_every > 0:
            raise ValueError(f"keyframe_every must be > 0, not {keyframe_every!r}")
        self.keyframe_every = keyframe_every
        self._robots: dict[str, _RobotState] = {}
        self._last_key = -math.inf
        self._t = 0.0

    def begin(self, team: Team[SimWorld], rules: Mapping[str, RuleSet]) -> dict[str, Any]:
        """The header (the first step's record is the first keyframe)."""
        from mapfocus.sim.monitor import robot_tree

        trees = {rid: robot_tree(m, rules[rid]) for rid, m in team.members.items()}
        self._robots = {rid: _RobotState(team.members[rid], t.nodes) for rid, t in trees.items()}
        sc = team.world.scenario
        header = {"type": "header", "format": FORMAT, "version": VERSION,
                  "scenario": sc.name, "seed": sc.seed, "dt": sc.dt,
                  "keyframe_every": self.keyframe_every,
                  "precision": {"xy": 10.0 ** -XY_DIGITS, "float": 10.0 ** -FLOAT_DIGITS},
                  "robots": {rid: {"xml": t.xml, "uids": [uid for uid, _ in t.nodes]}
                             for rid, t in trees.items()}}
        self._t = team.world.now
        return header

    def record(self, t: float) -> dict[str, Any] | None:
        """The record of the step whose trees ticked at ``t`` (None: nothing changed)."""
        self._t = t
        parts = {rid: r.delta() for rid, r in self._robots.items()}
        t = round(t, 6)
        if t >= self._last_key + self.keyframe_every - 1e-9:
            self._last_key = t
            return {"type": "key", "t": t,
                    "robots": {rid: r.keyframe() for rid, r in self._robots.items()}}
        changed = {rid: p for rid, p in parts.items() if p}
        return {"type": "delta", "t": t, "robots": changed} if changed else None

    def end(self) -> list[dict[str, Any]]:
        """The last records: the end record, the time of the last step
        (after a keyframe of the team as built, if the run took no step)."""
        first = [] if self._last_key > -math.inf else [self.record(self._t)]
        return [*(r for r in first if r is not None), {"type": "end", "t": round(self._t, 6)}]


class StateLogger:
    """Write ``DIR/state.jsonl.gz`` while a run steps (see the module doc).

    A :class:`~mapfocus.sim.run.RunObserver`: it reads the team after each
    step and changes nothing. ``keyframe_every`` is the simulated time
    between two keyframes.
    """

    def __init__(self, out_dir: str | Path, *, keyframe_every: float = KEYFRAME_EVERY) -> None:
        self.path = Path(out_dir) / STATE_FILE
        self.recorder = StateRecorder(keyframe_every=keyframe_every)
        self._sink: IO[str] | None = None
        self._raw: IO[bytes] = io.BytesIO()

    @property
    def files(self) -> list[str]:
        return [str(self.path)]

    def start(self, team: Team[SimWorld], rules: Mapping[str, RuleSet]) -> None:
        header = self.recorder.begin(team, rules)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        raw = open(self.path, "wb")  # noqa: SIM115 (closed in close)
        # No file name and mtime 0 in the gzip header: the same run, the same bytes.
        self._sink = io.TextIOWrapper(gzip.GzipFile(filename="", mode="wb", fileobj=raw,
                                                    mtime=0), encoding="utf-8")
        self._raw = raw
        self._sink.write(_line(header) + "\n")

    def step(self, t: float) -> None:
        assert self._sink is not None
        record = self.recorder.record(t)
        if record is not None:
            self._sink.write(_line(record) + "\n")

    def close(self) -> None:
        if self._sink is not None:
            for record in self.recorder.end():
                self._sink.write(_line(record) + "\n")
            self._sink.close()  # the gzip stream; its file is not closed by it
            self._raw.close()
            self._sink = None


# -- reading ------------------------------------------------------------------------------
class RobotView(NamedTuple):
    """One robot's state at one time: its world model and focused map (as
    :func:`~mapfocus.sim.run.focus_snapshot` lists them, sorted by id, rounded
    as the log is) and each node's BT.CPP status, by uid."""

    world_model: list[dict[str, Any]]
    focused_map: list[dict[str, Any]]
    statuses: dict[int, int]


@dataclass
class RobotMaps:
    """One robot's state as a reader rebuilds it: encoded objects by id
    (world model, focused map) and BT.CPP statuses by uid."""

    wm: dict[str, list[Any]] = field(default_factory=dict)
    fm: dict[str, list[Any]] = field(default_factory=dict)
    st: dict[int, int] = field(default_factory=dict)

    def view(self) -> RobotView:
        wm, fm = self.wm, self.fm
        return RobotView([object_dict(oid, wm[oid]) for oid in sorted(wm)],
                         [object_dict(oid, fm[oid]) for oid in sorted(fm)], dict(self.st))


def apply_record(maps: RobotMaps, record: Mapping[str, Any], robot: str,
                 uids: list[int]) -> set[str]:
    """Apply ``robot``'s part of a key or delta record to ``maps``
    (``uids``: the header's, for a keyframe's statuses); which parts it
    touched (``wm``, ``fm``, ``st``; a keyframe touches all three).

    >>> maps = RobotMaps()
    >>> key = {"type": "key", "t": 0.0, "robots": {"r0": {"wm": {"i1": ["item", 1.0, 2.0]},
    ...        "fm": {"i1": 0}, "st": [0, 0]}}}
    >>> sorted(apply_record(maps, key, "r0", [1, 2]))
    ['fm', 'st', 'wm']
    >>> delta = {"type": "delta", "t": 0.05, "robots": {"r0": {"fm": {"del": ["i1"]},
    ...          "st": [2, 1]}}}
    >>> sorted(apply_record(maps, delta, "r0", [1, 2])), maps.fm, maps.st
    (['fm', 'st'], {}, {1: 0, 2: 1})
    """
    part = record["robots"].get(robot)
    if part is None:
        return set()
    if record["type"] == "key":
        maps.wm = dict(part["wm"])
        maps.fm = {oid: maps.wm[oid] if row == 0 else row for oid, row in part["fm"].items()}
        maps.st = dict(zip(uids, part["st"], strict=True))
        return {"wm", "fm", "st"}
    for name, target in (("wm", maps.wm), ("fm", maps.fm)):
        change = part.get(name)
        if change is None:
            continue
        for oid in change.get("del", ()):
            target.pop(oid, None)
        for oid, row in change.get("set", {}).items():
            target[oid] = maps.wm[oid] if row == 0 else row
    st = part.get("st", ())
    for i in range(0, len(st), 2):
        maps.st[st[i]] = st[i + 1]
    return set(part)


@dataclass
class _Cursor:
    """A robot's state replayed up to record ``index`` (exclusive)."""

    index: int
    maps: RobotMaps = field(default_factory=RobotMaps)


@dataclass
class StateLog:
    """A state log read back (:func:`load_state`): the header's fields, and
    :meth:`at` to ask any robot's state at any time."""

    path: Path
    header: dict[str, Any]
    records: list[dict[str, Any]]
    end_t: float | None = None
    _times: list[float] = field(default_factory=list, repr=False)
    _keys: list[int] = field(default_factory=list, repr=False)
    _cursors: dict[str, _Cursor] = field(default_factory=dict, repr=False)
    #: One reader at a time moves the cursors (a threaded server may ask at once).
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def __post_init__(self) -> None:
        self._times = [r["t"] for r in self.records]
        self._keys = [i for i, r in enumerate(self.records) if r["type"] == "key"]

    @property
    def robots(self) -> list[str]:
        return list(self.header["robots"])

    def tree_xml(self, robot: str) -> str:
        """``robot``'s tree as BT.CPP XML, a ``_uid`` on every node."""
        return str(self._robot(robot)["xml"])

    @property
    def start(self) -> float:
        return float(self._times[0])

    @property
    def end(self) -> float:
        """The time of the run's last step (of the last record written, if
        the run was killed before its end record)."""
        return float(self.end_t if self.end_t is not None else self._times[-1])

    def times(self, robot: str | None = None) -> list[float]:
        """The times at which ``robot``'s state (anyone's, if None) changed."""
        return [r["t"] for r in self.records
                if robot is None or robot in r["robots"]]

    def at(self, robot: str, t: float) -> RobotView:
        """``robot``'s state after the last record at or before ``t`` (the
        first record's before it). Moving forward in time is incremental;
        safe to call from several threads."""
        uids = self._robot(robot)["uids"]
        stop = max(1, bisect.bisect_right(self._times, t + 1e-9))
        k = self._keys[bisect.bisect_right(self._keys, stop - 1) - 1]
        with self._lock:
            cur = self._cursors.get(robot)
            if cur is None or cur.index > stop or cur.index <= k:
                cur = _Cursor(k)  # from the keyframe: nearer, or the only way back
            for i in range(cur.index, stop):
                apply_record(cur.maps, self.records[i], robot, uids)
            cur.index = stop
            self._cursors[robot] = cur
            return cur.maps.view()


    def _robot(self, robot: str) -> dict[str, Any]:
        robots = self.header["robots"]
        if robot not in robots:
            raise StateLogError(f"{self.path}: no robot {robot!r} in the state log "
                                f"(robots: {', '.join(robots)})")
        return dict(robots[robot])

def _lines(path: Path) -> Iterator[str]:
    """The lines of a state log, gzip-compressed or not, read a chunk at a
    time. A gzip stream cut short (a run killed while writing) gives the
    lines it holds whole."""
    with open(path, "rb") as f:
        gzipped = f.read(2) == b"\x1f\x8b"
        f.seek(0)
        if not gzipped:
            for raw in f:
                yield raw.decode("utf-8")
            return
        inflate, rest = zlib.decompressobj(wbits=31), b""
        while chunk := f.read(1 << 20):
            *whole, rest = (rest + inflate.decompress(chunk)).split(b"\n")
            for raw in whole:
                yield raw.decode("utf-8")


def iter_records(where: str | Path) -> Iterator[dict[str, Any]]:
    """The records of the state log of a run's ``--out`` folder (or of the
    file itself), one at a time, checked as read: the header first, then
    keyframes and deltas (the first a keyframe), the end record last. A
    missing or malformed file is a :class:`StateLogError` naming it (and
    the line)."""
    path = Path(where)
    if path.is_dir():
        path = path / STATE_FILE
    try:
        n, ended = 0, False
        for n, line in enumerate(_lines(path), 1):
            record = _record(path, n, line)
            if ended:
                raise StateLogError(f"{path}:{n - 1}: an 'end' record before the last line")
            ended = record["type"] == "end"
            yield record
        if n == 0:
            raise StateLogError(f"{path}: not a mapfocus state log (no '{FORMAT}' header)")
        if n == 1:
            raise StateLogError(f"{path}: the state log has no keyframe after its header")
    except FileNotFoundError:
        raise StateLogError(f"{path}: no state log (a run's 'mapfocus run --out DIR' "
                            f"writes DIR/{STATE_FILE})") from None
    except (OSError, UnicodeDecodeError, zlib.error) as exc:
        raise StateLogError(f"{path}: cannot read the state log: {exc}") from None


def _record(path: Path, n: int, line: str) -> dict[str, Any]:
    """Line ``n`` of a state log, checked."""
    try:
        record = json.loads(line)
    except json.JSONDecodeError as exc:
        raise StateLogError(f"{path}:{n}: not a JSON line: {exc.msg}") from None
    kinds = ("header",) if n == 1 else ("key",) if n == 2 else ("key", "delta", "end")
    if not isinstance(record, dict) or record.get("type") not in kinds:
        if n == 2 and isinstance(record, dict):
            raise StateLogError(f"{path}: the state log has no keyframe after its header")
        raise StateLogError(f"{path}:{n}: not a state-log record"
                            + (" (the first line must be its header)" if n == 1 else ""))
    if n == 1 and record.get("format") != FORMAT:
        raise StateLogError(f"{path}: not a mapfocus state log (no '{FORMAT}' header)")
    if n == 1 and record.get("version") != VERSION:
        raise StateLogError(f"{path}: state log version {record.get('version')!r}; "
                            f"this mapfocus reads version {VERSION}")
    return record


def load_state(where: str | Path) -> StateLog:
    """The state log of a run's ``--out`` folder (or the file itself), read
    whole (:func:`iter_records`: the same checks)."""
    path = Path(where)
    records = list(iter_records(path))
    end = records.pop()["t"] if records[-1]["type"] == "end" else None
    return StateLog(path / STATE_FILE if path.is_dir() else path, records[0], records[1:], end)
