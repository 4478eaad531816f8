"""MCAP files of a run, for Foxglove and Lichtblick: ``run --mcap`` and ``mapfocus mcap``.

MCAP is the robotics log format Foxglove (and its open fork Lichtblick)
open. This module writes one file per run with the ``mcap`` package (the
only module that imports it, after :func:`~mapfocus.extras.require`), every
message JSON-encoded, from two sources: the trace (:mod:`mapfocus.sim.run`)
and the state log (:mod:`mapfocus.sim.statelog`). :class:`McapRecorder`
writes it while a run steps (a :class:`~mapfocus.sim.run.RunObserver`: the
trace is the same with or without it); :func:`convert` writes it from a
finished run's ``--out`` folder. Both feed one :class:`McapEncoder` the same
records in the same order, so they write the same bytes.

The channels
    ============================  ==========================  =======================
    topic                         schema                      what
    ============================  ==========================  =======================
    ``/arena``                    ``foxglove.SceneUpdate``    the arena's outline and
                                                              the home area, once
    ``/scene``                    ``foxglove.SceneUpdate``    every robot (disc, heading
                                                              arrow, label: id and
                                                              behaviour, STOPPED),
                                                              every 0.1 s
    ``/items``                    ``foxglove.SceneUpdate``    every item, when one
                                                              changed (at most every
                                                              0.1 s)
    ``/tf``                       ``foxglove.FrameTransform`` ``arena`` -> each robot's
                                                              frame, every 0.1 s
    ``/log``                      ``foxglove.Log``            decisions, events, faults,
                                                              robots stopping
    ``/ROBOT/behaviour``          ``mapfocus.Decision``       each decision record
    ``/ROBOT/world_model``        ``mapfocus.WorldModel``     its world model
    ``/ROBOT/focused_map``        ``mapfocus.FocusedMap``     its focused map
    ``/ROBOT/tree``               ``mapfocus.TreeStatus``     node statuses, on change
    ============================  ==========================  =======================

    The Foxglove schemas are embedded as their JSON Schemas (vendored from
    ``@foxglove/schemas`` in ``mapfocus/data/foxglove/``, MIT); mapfocus's own
    are :data:`OWN_SCHEMAS` (``schemas/mapfocus/*.json``). A map is published
    when it changed, at most every :data:`MAP_PERIOD` s (a change is at most
    that late; the full map each time, for Foxglove's Raw Messages panel),
    and at every keyframe of the state log. Log levels: message traffic
    DEBUG; decisions that change the behaviour, grips, releases and
    deliveries INFO (other decisions DEBUG); refused actions, fault ends and
    robots running again WARNING; faults starting and robots stopping ERROR.

Time
    Every log time is simulated time in nanoseconds from the epoch
    (:data:`EPOCH_NS` = 0: Foxglove shows 1970-01-01 00:00:00 + the run's
    seconds), never the wall clock, and nothing else varies: the same run
    gives the same bytes in any process. The MCAP is zstd-compressed in
    1 MiB chunks.

>>> import io, tempfile
>>> from mapfocus.lang.scenario import load_scenario
>>> from mapfocus.sim.run import run_scenario
>>> sc = load_scenario("scenarios/foraging.yaml").with_overrides(robots=2, items=1)
>>> path = tempfile.mkdtemp() + "/run.mcap"
>>> _ = run_scenario(sc, time_limit=1.0, observers=[McapRecorder(path)])
>>> counts = message_counts(path)
>>> counts["/arena"], counts["/scene"], counts["/tf"], counts["/items"]
(1, 10, 20, 1)
>>> sorted(counts)[:4]
['/arena', '/items', '/log', '/r0/behaviour']
"""

from __future__ import annotations

import hashlib
import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from mapfocus.bt.status import BTCPP_NAMES
from mapfocus.errors import MapFocusError
from mapfocus.extras import require
from mapfocus.lang.rules import RuleSet
from mapfocus.sim.statelog import (
    RobotMaps,
    StateLogError,
    StateRecorder,
    apply_record,
    iter_records,
)

require("mcap", "mcap")
from mcap.reader import make_reader  # noqa: E402  (after require: one line if missing)
from mcap.writer import CompressionType, Writer  # noqa: E402

if TYPE_CHECKING:
    from mapfocus.robot.team import Team
    from mapfocus.sim.world import SimWorld

__all__ = ["EPOCH_NS", "FOXGLOVE_SCHEMAS", "MAP_PERIOD", "OWN_SCHEMAS", "SCENE_PERIOD",
           "McapEncoder", "McapError", "McapRecorder", "convert", "foxglove_schema",
           "message_counts", "read_messages"]

#: Log time of simulated time 0, in nanoseconds (the Unix epoch).
EPOCH_NS = 0
#: Simulated seconds between two /scene and /tf samples.
SCENE_PERIOD = 0.1
#: The shortest simulated time between two publications of one robot's map.
MAP_PERIOD = 0.5
#: The well-known Foxglove schemas used, by name: their vendored file.
FOXGLOVE_SCHEMAS = {"foxglove.SceneUpdate": "SceneUpdate.json", "foxglove.Log": "Log.json",
                    "foxglove.FrameTransform": "FrameTransform.json"}

# Log levels of foxglove.Log.
DEBUG, INFO, WARNING, ERROR = 1, 2, 3, 4
#: BT.CPP's status names, by code.
STATUS_NAMES = BTCPP_NAMES


class McapError(MapFocusError):
    """An MCAP file that cannot be written or read, or a run folder that
    cannot be converted."""


# -- schemas ------------------------------------------------------------------------------
def foxglove_schema(name: str) -> dict[str, Any]:
    """The vendored JSON Schema of a well-known Foxglove schema.

    >>> foxglove_schema("foxglove.Log")["title"]
    'foxglove.Log'
    """
    text = resources.files("mapfocus") / "data" / "foxglove" / FOXGLOVE_SCHEMAS[name]
    schema: dict[str, Any] = json.loads(text.read_text(encoding="utf-8"))
    return schema


_OBJECT = {"type": "object", "required": ["id", "type", "x", "y", "attributes"],
           "additionalProperties": False,
           "properties": {"id": {"type": "string"}, "type": {"type": "string"},
                          "x": {"type": ["number", "null"], "description": "m (null: EveryWhere)"},
                          "y": {"type": ["number", "null"]},
                          "attributes": {"type": "object"}}}


def _map_schema(name: str, what: str) -> dict[str, Any]:
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": name,
            "description": f"One robot's {what} (positions to 1 mm, other floats to 1e-3)",
            "type": "object", "required": ["robot", "t", "objects"],
            "additionalProperties": False,
            "properties": {"robot": {"type": "string"},
                           "t": {"type": "number", "description": "simulated time (s)"},
                           "objects": {"type": "array", "items": _OBJECT}}}


#: mapfocus's own channels' JSON Schemas, by schema name.
OWN_SCHEMAS: dict[str, dict[str, Any]] = {
    "mapfocus.WorldModel": _map_schema("mapfocus.WorldModel", "world model"),
    "mapfocus.FocusedMap": _map_schema("mapfocus.FocusedMap", "focused map"),
    "mapfocus.Decision": {
        "$schema": "https://json-schema.org/draft/2020-12/schema", "title": "mapfocus.Decision",
        "description": "A robot's Selector decision (the trace's decision record)",
        "type": "object", "additionalProperties": False,
        "required": ["robot", "t", "behaviour", "role", "active", "state", "rule", "fired",
                     "conditions", "choice", "work"],
        "properties": {
            "robot": {"type": "string"}, "t": {"type": "number"},
            "behaviour": {"type": ["string", "null"]}, "role": {"type": ["string", "null"]},
            "active": {"type": "string",
                       "description": "BEHAVIOUR or BEHAVIOUR@role ('': no behaviour)"},
            "state": {"type": "string", "description": "the Selector FSA's state"},
            "rule": {"type": ["integer", "null"], "description": "the rule's index"},
            "fired": {"type": ["string", "null"], "description": "the transition taken"},
            "conditions": {"type": "object", "additionalProperties": {"type": "boolean"}},
            "choice": {"type": ["string", "null"]}, "work": {"type": "integer"}}},
    "mapfocus.TreeStatus": {
        "$schema": "https://json-schema.org/draft/2020-12/schema", "title": "mapfocus.TreeStatus",
        "description": "A robot's behaviour-tree node statuses (BT.CPP's names)",
        "type": "object", "additionalProperties": False,
        "required": ["robot", "t", "running", "nodes"],
        "properties": {
            "robot": {"type": "string"}, "t": {"type": "number"},
            "running": {"type": "array", "items": {"type": "string"},
                        "description": "the RUNNING nodes' names, in document order"},
            "nodes": {"type": "array", "items": {
                "type": "object", "required": ["uid", "name", "status"],
                "additionalProperties": False,
                "properties": {"uid": {"type": "integer"}, "name": {"type": "string"},
                               "status": {"enum": list(STATUS_NAMES.values())}}}}}},
}


# -- message helpers ----------------------------------------------------------------------
def _ns(t: float) -> int:
    return EPOCH_NS + round(t * 1e9)


def _stamp(t: float) -> dict[str, int]:
    ns = _ns(t)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _pose(x: float, y: float, z: float = 0.0, yaw: float = 0.0) -> dict[str, Any]:
    return {"position": {"x": x, "y": y, "z": z},
            "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}}


def _colour(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


def _behaviour_colour(name: str) -> dict[str, float]:
    """A fixed colour per behaviour (a digest, not ``hash``: the same in every process)."""
    d = hashlib.sha256(name.encode()).digest()
    return _colour(0.25 + d[0] / 340, 0.25 + d[1] / 340, 0.25 + d[2] / 340)


RED, GREY, GREEN = _colour(0.9, 0.1, 0.1), _colour(0.5, 0.5, 0.5), _colour(0.2, 0.7, 0.3, 0.35)
ITEM_FREE, ITEM_HELD = _colour(0.95, 0.8, 0.1), _colour(0.95, 0.45, 0.05)


def _entity(t: float, eid: str, **primitives: list[dict[str, Any]]) -> dict[str, Any]:
    """A SceneEntity in the ``arena`` frame that lasts until replaced."""
    entity: dict[str, Any] = {"timestamp": _stamp(t), "frame_id": "arena", "id": eid,
                              "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False,
                              "metadata": []}
    for kind in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts",
                 "models"):
        entity[kind] = primitives.get(kind, [])
    return entity


def _cylinder(x: float, y: float, radius: float, height: float,
              colour: dict[str, float]) -> dict[str, Any]:
    return {"pose": _pose(x, y, height / 2), "size": {"x": 2 * radius, "y": 2 * radius,
                                                      "z": height},
            "bottom_scale": 1.0, "top_scale": 1.0, "color": colour}


def _text(x: float, y: float, z: float, text: str, colour: dict[str, float]) -> dict[str, Any]:
    return {"pose": _pose(x, y, z), "billboard": True, "font_size": 14.0,
            "scale_invariant": True, "color": colour, "text": text}


def _event_level(event: str) -> int:
    word = event.split(" ", 1)[0]
    if word in ("send", "deliver", "lose", "duplicate"):
        return DEBUG
    if word in ("fail",) or event.startswith("fault start"):
        return ERROR
    if word in ("refuse",) or event.startswith("fault end"):
        return WARNING
    return INFO


def _tree_names(xml: str) -> dict[int, str]:
    """Each uid's node name in a BT.CPP XML (its ``name``, else its tag)."""
    return {int(e.attrib["_uid"]): e.attrib.get("name", e.tag)
            for e in ET.fromstring(xml).iter() if "_uid" in e.attrib}


# -- the encoder --------------------------------------------------------------------------
@dataclass
class _Robot:
    """What the encoder keeps of one robot between records."""

    maps: RobotMaps = field(default_factory=RobotMaps)
    uids: list[int] = field(default_factory=list)
    names: dict[int, str] = field(default_factory=dict)
    pending: set[str] = field(default_factory=set)
    published: dict[str, float] = field(default_factory=dict)
    active: str | None = None


class McapEncoder:
    """Turn trace records and state-log records into one MCAP file.

    Feed :meth:`trace` the trace's records and :meth:`state` the state
    log's, in the order a run makes them: the trace header, the state log's
    header, then for every step its decision records, its step record, and
    the state record of the step (if any; the first is a keyframe); the
    state log's end record last. :meth:`finish` ends the file.
    """

    def __init__(self, output: IO[bytes]) -> None:
        self.writer = Writer(output, chunk_size=1 << 20, compression=CompressionType.ZSTD)
        self.writer.start(profile="", library="mapfocus")
        self._schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}
        self._sequence: dict[int, int] = {}
        self._robots: dict[str, _Robot] = {}
        self._header: dict[str, Any] = {}
        self._every = 1
        self._items: list[list[Any]] | None = None
        self._item_ids: set[str] = set()
        self._stopped: list[str] = []
        self._unsampled: dict[str, Any] | None = None
        self._finished = False

    # channels and messages
    def _channel(self, topic: str, schema: str) -> None:
        if schema not in self._schemas:
            body = foxglove_schema(schema) if schema in FOXGLOVE_SCHEMAS else OWN_SCHEMAS[schema]
            data = json.dumps(body, sort_keys=True, separators=(",", ":")).encode()
            self._schemas[schema] = self.writer.register_schema(schema, "jsonschema", data)
        self.channels[topic] = self.writer.register_channel(topic, "json",
                                                            self._schemas[schema])

    def _publish(self, topic: str, t: float, message: Mapping[str, Any]) -> None:
        channel = self.channels[topic]
        seq = self._sequence.get(channel, 0)
        self._sequence[channel] = seq + 1
        data = json.dumps(message, sort_keys=True, separators=(",", ":"),
                          allow_nan=False).encode()
        self.writer.add_message(channel, log_time=_ns(t), data=data, publish_time=_ns(t),
                                sequence=seq)

    def _log(self, t: float, level: int, name: str, message: str) -> None:
        self._publish("/log", t, {"timestamp": _stamp(t), "level": level, "message": message,
                                  "name": name, "file": "", "line": 0})

    # the trace
    def trace(self, record: Mapping[str, Any]) -> None:
        """One trace record (header, step, decision; a summary is ignored)."""
        kind = record.get("type")
        if kind == "header":
            self._trace_header(record)
        elif kind == "step":
            self._step(record)
        elif kind == "decision":
            self._decision(record)

    def _trace_header(self, h: Mapping[str, Any]) -> None:
        self._header = dict(h)
        self._every = max(1, round(SCENE_PERIOD / h["dt"]))
        self.writer.add_metadata("mapfocus", {
            "scenario": str(h["scenario"]), "seed": str(h["seed"]), "dt": repr(h["dt"]),
            "robots": ",".join(r["id"] for r in h["robots"]),
            "time_limit": repr(h["time_limit"]), "epoch_ns": str(EPOCH_NS)})
        self._channel("/arena", "foxglove.SceneUpdate")
        self._channel("/scene", "foxglove.SceneUpdate")
        self._channel("/items", "foxglove.SceneUpdate")
        self._channel("/tf", "foxglove.FrameTransform")
        self._channel("/log", "foxglove.Log")
        for r in h["robots"]:
            self._robots[r["id"]] = _Robot()
            self._channel(f"/{r['id']}/behaviour", "mapfocus.Decision")
        self._publish("/arena", 0.0, {"deletions": [], "entities": self._arena()})
        faults = h.get("faults") or []
        if faults:
            self._log(0.0, INFO, "world", "faults: " + ", ".join(
                f"{f['name']} ({f['kind']})" for f in faults))

    def _arena(self) -> list[dict[str, Any]]:
        a = self._header["arena"]
        w, hgt = a["width"], a["height"]
        outline = {"type": 1, "pose": _pose(0.0, 0.0), "thickness": 0.03,
                   "scale_invariant": False, "color": GREY, "colors": [], "indices": [],
                   "points": [{"x": x, "y": y, "z": 0.0}
                              for x, y in ((0, 0), (w, 0), (w, hgt), (0, hgt))]}
        x0, y0, x1, y1 = a["home"]
        home = {"pose": _pose((x0 + x1) / 2, (y0 + y1) / 2, 0.0025),
                "size": {"x": x1 - x0, "y": y1 - y0, "z": 0.005}, "color": GREEN}
        return [_entity(0.0, "arena", lines=[outline]),
                _entity(0.0, "home", cubes=[home], texts=[_text(
                    (x0 + x1) / 2, (y0 + y1) / 2, 0.05, "home", GREY)])]

    def _step(self, s: Mapping[str, Any]) -> None:
        t = s["t"]
        for event in s.get("events", ()):
            self._log(t, _event_level(event), "world", event)
        stopped = list(s.get("stopped", ()))
        changed = stopped != self._stopped
        if changed:
            for rid in sorted(set(stopped) - set(self._stopped)):
                self._log(t, ERROR, rid, f"{rid} stopped")
            for rid in sorted(set(self._stopped) - set(stopped)):
                self._log(t, WARNING, rid, f"{rid} running again")
            self._stopped = stopped
        if s["tick"] % self._every == 0 or changed:
            self._sample(s)
        else:
            self._unsampled = dict(s)

    def _sample(self, s: Mapping[str, Any]) -> None:
        """The /scene and /tf messages of one step record."""
        self._unsampled = None
        t = s["t"]
        radius = {r["id"]: r["radius"] for r in self._header["robots"]}
        stopped = set(s.get("stopped", ()))
        entities = []
        for rid, x, y, heading, held, active, *_ in s["robots"]:
            r = radius[rid]
            colour = RED if rid in stopped else _behaviour_colour(active or "-")
            label = f"{rid} {active}" + (" STOPPED" if rid in stopped else "")
            arrow = {"pose": _pose(x, y, 0.06, heading), "shaft_length": 1.2 * r,
                     "shaft_diameter": 0.03, "head_length": 0.08, "head_diameter": 0.08,
                     "color": _colour(0.1, 0.1, 0.1)}
            entities.append(_entity(
                t, f"robot/{rid}", cylinders=[_cylinder(x, y, r, 0.05, colour)],
                arrows=[arrow], texts=[_text(x, y, 0.3, label, colour)],
                ) | {"metadata": [{"key": "behaviour", "value": active or ""},
                                  {"key": "held", "value": held or ""}]})
            self._publish("/tf", t, {"timestamp": _stamp(t), "parent_frame_id": "arena",
                                     "child_frame_id": rid,
                                     "translation": {"x": x, "y": y, "z": 0.0},
                                     "rotation": _pose(x, y, 0.0, heading)["orientation"]})
        self._publish("/scene", t, {"entities": entities, "deletions": []})
        if s["items"] != self._items:
            self._publish_items(t, s["items"])

    def _publish_items(self, t: float, items: list[list[Any]]) -> None:
        """/items: every item, whenever one moved, was taken or went home
        (each message is whole: Foxglove shows the last one after a seek)."""
        ir = self._header["item_radius"]
        entities = [_entity(t, f"item/{iid}", cylinders=[_cylinder(
            x, y, ir, 0.04, ITEM_HELD if holder else ITEM_FREE)]) for iid, x, y, holder in items]
        ids = {e["id"] for e in entities}
        gone = sorted(self._item_ids - ids)
        self._items, self._item_ids = items, ids
        self._publish("/items", t, {"entities": entities, "deletions": [
            {"timestamp": _stamp(t), "type": 0, "id": eid} for eid in gone]})

    def _decision(self, d: Mapping[str, Any]) -> None:
        t, rid = d["t"], d["robot"]
        # Decision.key: what the tree switches on
        active = "" if d["behaviour"] is None else d["behaviour"] if d["role"] is None \
            else f"{d['behaviour']}@{d['role']}"
        self._publish(f"/{rid}/behaviour", t, {
            "robot": rid, "t": t, "behaviour": d["behaviour"], "role": d["role"],
            "active": active, "state": d["state"], "rule": d["rule"], "fired": d["fired"],
            "conditions": d["conditions"], "choice": d["choice"], "work": d["work"]})
        robot = self._robots[rid]
        level = INFO if active != robot.active else DEBUG
        robot.active = active
        self._log(t, level, rid, f"{active or '(no behaviour)'} (state {d['state']}, "
                  f"rule {d['rule']}"
                  + (f", fired {d['fired']}" if d["fired"] else "") + ")")

    # the state log
    def state(self, record: Mapping[str, Any]) -> None:
        """One state-log record (header, key, delta, end)."""
        kind = record["type"]
        if kind == "header":
            for rid in sorted(record["robots"]):
                tree = record["robots"][rid]
                robot = self._robots.setdefault(rid, _Robot())
                robot.uids, robot.names = list(tree["uids"]), _tree_names(tree["xml"])
                self._channel(f"/{rid}/world_model", "mapfocus.WorldModel")
                self._channel(f"/{rid}/focused_map", "mapfocus.FocusedMap")
                self._channel(f"/{rid}/tree", "mapfocus.TreeStatus")
            return
        t = record["t"]
        if kind == "end":
            self._flush(t, force=True)
            return
        for rid in sorted(record["robots"]):
            robot = self._robots[rid]
            parts = apply_record(robot.maps, record, rid, robot.uids)
            robot.pending |= parts - {"st"}
            if "st" in parts:
                self._tree(t, rid, robot)
        self._flush(t, force=kind == "key")

    def _flush(self, t: float, *, force: bool) -> None:
        """Publish the maps that changed and are due (all pending ones if ``force``)."""
        for rid in sorted(self._robots):
            robot = self._robots[rid]
            for part in sorted(robot.pending):
                if not force and t < robot.published.get(part, -math.inf) + MAP_PERIOD - 1e-9:
                    continue
                view = robot.maps.view()
                objects = view.world_model if part == "wm" else view.focused_map
                topic = f"/{rid}/world_model" if part == "wm" else f"/{rid}/focused_map"
                self._publish(topic, t, {"robot": rid, "t": t, "objects": objects})
                robot.published[part] = t
                robot.pending.discard(part)

    def _tree(self, t: float, rid: str, robot: _Robot) -> None:
        st, names = robot.maps.st, robot.names
        nodes = [{"uid": uid, "name": names.get(uid, str(uid)), "status": STATUS_NAMES[st[uid]]}
                 for uid in robot.uids]
        self._publish(f"/{rid}/tree", t, {
            "robot": rid, "t": t, "nodes": nodes,
            "running": [n["name"] for n in nodes if n["status"] == "RUNNING"]})

    def finish(self) -> None:
        """Write the last step's scene if it was not sampled; end the file."""
        if self._finished:
            return
        self._finished = True
        if self._unsampled is not None:
            self._sample(self._unsampled)
        self.writer.finish()  # type: ignore[no-untyped-call]  # (mcap has no annotation)


# -- writing while a run steps ------------------------------------------------------------
class McapRecorder:
    """Write ``path`` (an MCAP file) while a run steps (see the module doc).

    A :class:`~mapfocus.sim.run.RunObserver` that is also handed the trace's
    lines (``trace_line``); its state records are made by its own
    :class:`~mapfocus.sim.statelog.StateRecorder`, as the state log's are,
    and pass through JSON as the file's do: the converter of the run's
    ``--out`` folder writes the same bytes.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.recorder = StateRecorder()
        self._file: IO[bytes] | None = None
        self._encoder: McapEncoder | None = None
        self._waiting: list[dict[str, Any]] = []

    @property
    def files(self) -> list[str]:
        return [str(self.path)]

    def start(self, team: Team[SimWorld], rules: Mapping[str, RuleSet]) -> None:
        self._waiting = [_through_json(self.recorder.begin(team, rules))]
        try:
            self._file = open(self.path, "wb")  # noqa: SIM115 (closed in close)
        except OSError as exc:
            raise McapError(f"{self.path}: cannot write the MCAP file: {exc.strerror}") from None
        self._encoder = McapEncoder(self._file)

    def trace_line(self, line: str) -> None:
        assert self._encoder is not None
        record = json.loads(line)
        self._encoder.trace(record)
        if record.get("type") == "header":  # the state log's header comes next
            for r in self._waiting:
                self._encoder.state(r)
            self._waiting = []

    def step(self, t: float) -> None:
        assert self._encoder is not None
        record = self.recorder.record(t)
        if record is not None:
            self._encoder.state(_through_json(record))

    def close(self) -> None:
        if self._encoder is not None:
            for record in self.recorder.end():
                self._encoder.state(_through_json(record))
            self._encoder.finish()
            self._encoder = None
        if self._file is not None:
            self._file.close()
            self._file = None


def _through_json(record: Mapping[str, Any]) -> dict[str, Any]:
    """``record`` as the state log's reader gets it back (sorted keys; JSON
    keys are strings): what the converter feeds the encoder."""
    back: dict[str, Any] = json.loads(json.dumps(record, sort_keys=True,
                                                 separators=(",", ":")))
    return back


# -- converting a run's folder ------------------------------------------------------------
def convert(out_dir: str | Path, path: str | Path) -> Path:
    """Write ``path``, the MCAP file of the run in ``out_dir`` (its
    ``trace.jsonl`` and ``state.jsonl.gz``): the bytes ``run --mcap`` wrote
    for that run. A folder that is not a run's is a :class:`McapError`."""
    folder, target = Path(out_dir), Path(path)
    trace = folder / "trace.jsonl"
    if not folder.is_dir():
        what = "not a folder" if folder.exists() else "no such folder"
        raise McapError(f"{folder}: {what} (give a run's 'mapfocus run --out DIR' folder)")
    if not trace.is_file():
        raise McapError(f"{folder}: not a run's folder: it has no trace.jsonl")
    try:
        with open(target, "wb") as sink:
            encoder = McapEncoder(sink)
            _feed(encoder, _trace_records(trace), iter_records(folder))
            encoder.finish()
    except StateLogError as exc:
        target.unlink(missing_ok=True)
        raise McapError(f"{exc} (the MCAP needs it: run again with --out)") from None
    except OSError as exc:  # the trace unreadable, or the MCAP file unwritable
        target.unlink(missing_ok=True)
        raise McapError(f"{exc.filename or target}: {exc.strerror}") from None
    except McapError:
        target.unlink(missing_ok=True)  # no half-written file left behind
        raise
    return target


def _trace_records(trace: Path) -> Iterator[dict[str, Any]]:
    with open(trace, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            try:
                record = json.loads(line)
            except json.JSONDecodeError as exc:
                raise McapError(f"{trace}:{n}: not a JSON line: {exc.msg}") from None
            if not isinstance(record, dict) or "type" not in record:
                raise McapError(f"{trace}:{n}: not a trace record")
            if n == 1 and record["type"] != "header":
                raise McapError(f"{trace}:1: not a trace (its first line is no header)")
            yield record


def _feed(encoder: McapEncoder, trace: Iterable[dict[str, Any]],
          states: Iterator[dict[str, Any]]) -> None:
    """The run's order (:class:`McapEncoder`): a step's state record follows
    its step record (whose time is the step's end, one dt after it ticked)."""
    header = next(states)  # read first: a folder without a state log fails here
    waiting = next(states, None)
    for record in trace:
        if record["type"] == "summary":
            break
        try:
            encoder.trace(record)
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise McapError(f"a damaged trace record ({record.get('type')}, "
                            f"t = {record.get('t')}): {exc!r}") from None
        if record["type"] == "header":
            encoder.state(header)
        elif record["type"] == "step":
            while waiting is not None and waiting["t"] < record["t"] - 1e-9:
                encoder.state(waiting)
                waiting = next(states, None)
    while waiting is not None:
        encoder.state(waiting)
        waiting = next(states, None)


# -- reading ------------------------------------------------------------------------------
def read_messages(path: str | Path) -> Iterator[tuple[str, str, int, dict[str, Any]]]:
    """Every message of an MCAP file as (topic, schema name, log time in ns,
    the decoded JSON), in the file's order."""
    try:
        with open(path, "rb") as f:
            for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
                yield (channel.topic, schema.name if schema else "", message.log_time,
                       json.loads(message.data))
    except OSError as exc:
        raise McapError(f"{path}: cannot read the MCAP file: {exc.strerror}") from None


def message_counts(path: str | Path) -> dict[str, int]:
    """How many messages each channel (by topic) of an MCAP file holds, from
    the statistics of its summary (read without the messages; the tests
    check them against a count of every message, by two readers)."""
    try:
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
    except OSError as exc:
        raise McapError(f"{path}: cannot read the MCAP file: {exc.strerror}") from None
    if summary is None or summary.statistics is None:
        raise McapError(f"{path}: the MCAP file has no summary statistics")
    counts = summary.statistics.channel_message_counts
    return dict(sorted((ch.topic, counts.get(cid, 0)) for cid, ch in summary.channels.items()))
