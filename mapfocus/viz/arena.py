"""Pictures of a simulated run: the arena (Fig. 4), one robot's map focus (Fig. 5), animations.

``mapfocus run SCENARIO --out DIR`` leaves two files in ``DIR`` that this
module reads; nothing in the simulator or the core imports it.

``DIR/trace.jsonl``
    JSON Lines. Line 1 is the *header* (scenario, seed, time step, arena size
    and home area, item and support radius, the robots' specs, focus
    settings). Then one *step* record per simulation step (each robot's pose,
    held item, active behaviour and map sizes; each item's position and
    holder; the step's events; the delivered count), with *decision* records
    interleaved, and a *summary* record last. :func:`read_trace` reads the
    header at once and the steps lazily, one line at a time, so a trace of
    24000 steps never sits in memory; :func:`frame_at` and
    :func:`sample_frames` pick steps from that stream.

``DIR/focus.json``
    One robot's world model and focused map at one instant
    (:func:`read_focus`). Objects located *EveryWhere* (section 4.1 of the
    paper: communications, intentions) have ``x`` and ``y`` null.

What they are read into
    A :class:`Trace` has a :class:`TraceHeader` (one :class:`RobotInfo` per
    robot: id, type, sizes) and yields one :class:`TraceFrame` per step (a
    :class:`RobotPose` per robot, an :class:`ItemState` per item). These are
    records of a file, not the live objects of the same names elsewhere: the
    names ``RobotState``, ``RobotSpec`` and ``Frame`` this module used to
    have still import, with a DeprecationWarning, until the next release.

The pictures
    * :func:`draw_arena` -- a top-down snapshot like Fig. 4: walls, the shaded
      home area, items (a held item has a dark rim, a link to its holder and
      the dashed circle of the support radius in which a mate must stay),
      robots as discs of their true radius with a heading line, each labelled
      with its id and active behaviour. Labels are measured with the Agg
      renderer and nudged, ring by ring, to the first spot that overlaps no
      other label (and, if possible, no robot); a moved label gets a thin
      leader line. A side panel holds the legend, the count of robots per
      active behaviour and the step's events.
    * :func:`draw_focus` -- two panels like Fig. 5, same axes: the robot's
      world model and its focused map. Objects are drawn by type with distinct
      markers; in the world-model panel an object the focus dropped is hollow.
      The robot's pose is drawn in both. EveryWhere objects have no place on a
      map, so a box under each panel counts them by type.
    * :func:`animate` -- the arena snapshot of each frame into a GIF (Pillow)
      or an MP4 (ffmpeg, if installed). The static parts (axes and ticks,
      walls, home, legend) are rendered once; per frame the kept moving
      artists are updated and drawn over that background, and a text drawn
      before (a label, the census, the events) is pasted from its kept
      pixels: a frame costs a fraction of a full redraw and looks the same.
    * :func:`write_pictures` -- all of the above from an output directory.

Every text the tests look at carries a ``gid``: ``title`` (its first line: scenario, seed,
team, focus), ``title:time`` (its second: ``t`` and delivered count), ``label:ROBOT``,
``census``, ``events``, ``panel:world_model``, ``panel:focused_map``,
``everywhere:world_model``, ``everywhere:focused_map``; scatter collections of
:func:`draw_focus` are ``objects:PANEL:TYPE:in`` (in the focused map) or
``...:out`` (dropped by the focus).

Only matplotlib's object API with the Agg canvas is used (no ``pyplot``), as
in :mod:`mapfocus.viz.graphdraw`, so drawing never touches the process's matplotlib
backend and works without a display. Figure sizes and dpi are fixed and PNG
metadata is left out, so the same input gives the same bytes.

Picking frames needs no drawing at all::

    >>> frames = [TraceFrame(tick=i, t=i * 0.5, robots=(), items=(), events=(), delivered=0)
    ...           for i in range(5)]
    >>> frame_at(frames, 1.2).t          # the last step at or before t = 1.2 s
    1.0
    >>> [f.t for f in sample_frames(frames, 1.0)]
    [0.0, 1.0, 2.0]
"""

from __future__ import annotations

import itertools
import json
import math
import warnings
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, NamedTuple, TypeAlias, TypeVar

import numpy as np
import numpy.typing as npt
from matplotlib.animation import FFMpegWriter, PillowWriter
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle, Wedge
from matplotlib.text import Text
from matplotlib.transforms import Bbox
from PIL import Image

from mapfocus.errors import MapFocusError

__all__ = [
    "MAX_ANIMATION_FRAMES",
    "FocusObject",
    "FocusSnapshot",
    "ItemState",
    "PictureError",
    "RobotInfo",
    "RobotPose",
    "Trace",
    "TraceFormatError",
    "TraceFrame",
    "TraceHeader",
    "animate",
    "check_animation",
    "draw_arena",
    "draw_focus",
    "frame_at",
    "read_focus",
    "read_trace",
    "sample_frames",
    "write_pictures",
]

#: :func:`write_pictures` samples the trace so that an animation has at most this many frames.
MAX_ANIMATION_FRAMES = 300

_EPS = 1e-9  # s: a step "at" t may carry float noise (0.6 written as 0.6000000000000001)
PathLike: TypeAlias = str | Path
Rect: TypeAlias = tuple[float, float, float, float]  # x0, y0, x1, y1 in display pixels
_A = TypeVar("_A", bound=Artist)


class PictureError(MapFocusError, ValueError):
    """A picture cannot be made as asked (e.g. an MP4 without ffmpeg, an unknown suffix)."""


class TraceFormatError(PictureError):
    """A trace or focus file is missing or does not follow the format.

    The message starts with ``FILE:LINE:`` (or ``FILE:`` when no line is to
    blame), like a compiler's, so an editor can jump to the culprit.
    """

    def __init__(self, path: PathLike, line: int | None, reason: str) -> None:
        self.path = Path(path)
        self.line = line
        self.reason = reason
        where = f"{self.path}:{line}" if line is not None else str(self.path)
        super().__init__(f"{where}: {reason}")


# -- the data ----------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class RobotInfo:
    """A robot as the trace header declares it (sizes in metres, field of view in degrees).

    What stays fixed during a run; where the robot is at each step is a
    :class:`RobotPose`. (The simulator's own robot description is
    :class:`mapfocus.sim.kinematic.RobotSpec`; this is what the trace keeps of it.)
    """

    id: str
    type: str
    radius: float
    range: float
    camera_range: float
    camera_fov: float


@dataclass(frozen=True, slots=True)
class TraceHeader:
    """Line 1 of ``trace.jsonl``: what stays fixed during the run.

    ``home`` is the home area as ``(x0, y0, x1, y1)`` in metres; ``items``
    the number of items of the run (None if the header does not say; a step
    then gives ``delivered + len(items)``); ``raw`` is the header record as
    read, for fields this module does not interpret.
    """

    scenario: str
    seed: int
    dt: float
    width: float
    height: float
    home: tuple[float, float, float, float]
    item_radius: float
    support_radius: float
    robots: tuple[RobotInfo, ...]
    focus_enabled: bool
    focus_strength: float
    items: int | None = None
    raw: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def robot(self, robot_id: str) -> RobotInfo | None:
        """The spec of robot ``robot_id``, or None if the header does not declare it."""
        for spec in self.robots:
            if spec.id == robot_id:
                return spec
        return None


class RobotPose(NamedTuple):
    """One robot in one step: pose (metres, radians counter-clockwise from +x) and mind.

    "Mind" is what a picture shows of it: the held item, the active
    behaviour's key, the sizes of the world model and the focused map. The
    robot's full state as its behaviours see it is
    :class:`mapfocus.model.robotstate.RobotState`; this is one line of a trace.
    """

    id: str
    x: float
    y: float
    heading: float
    held: str | None
    behaviour: str  # the active behaviour's key; "" when none
    world_model_size: int
    focused_map_size: int


class ItemState(NamedTuple):
    """One item in one step; ``held_by`` is the gripping robot's id or None."""

    id: str
    x: float
    y: float
    held_by: str | None


@dataclass(frozen=True, slots=True)
class TraceFrame:
    """One step record of the trace: the state of the arena at simulated time ``t`` (s).

    ``items`` are the items still in the arena (a delivered item is removed),
    so ``delivered + len(items)`` is the number of items of the run.
    """

    tick: int
    t: float
    robots: tuple[RobotPose, ...]
    items: tuple[ItemState, ...]
    events: tuple[str, ...]
    delivered: int
    #: The robots a ``stop`` fault holds in this step (a scenario with ``faults:``).
    stopped: tuple[str, ...] = ()


class Trace:
    """A ``trace.jsonl`` file: its :attr:`header`, read at once, and its steps, read lazily.

    Iterating a :class:`Trace` reads the file again from the top, one line at
    a time, and yields a :class:`TraceFrame` per step record; decision records are
    skipped. Once a pass has reached the summary record, :attr:`summary`
    holds it. Each pass opens the file for as long as it runs, so a trace can
    be read any number of times and none is kept in memory.
    """

    def __init__(self, path: PathLike) -> None:
        self.path = Path(path)
        self.summary: dict[str, Any] | None = None
        try:
            with self.path.open(encoding="utf-8") as f:
                first = f.readline()
        except OSError as exc:
            raise TraceFormatError(self.path, None, f"cannot read the trace ({exc.strerror})") \
                from None
        except UnicodeDecodeError:
            raise TraceFormatError(self.path, 1, "not UTF-8 text") from None
        if not first.strip():
            raise TraceFormatError(self.path, 1, "empty trace: line 1 must be the header record")
        record = _json_line(self.path, 1, first)
        if record.get("type") != "header":
            raise TraceFormatError(self.path, 1, "missing header: line 1 must be a record "
                                   f'with "type": "header", not {record.get("type")!r}')
        self.header = _parse_header(self.path, record)

    def __iter__(self) -> Iterator[TraceFrame]:
        try:
            with self.path.open(encoding="utf-8") as f:
                for number, line in enumerate(f, start=1):
                    if number == 1 or not line.strip():
                        continue
                    record = _json_line(self.path, number, line)
                    kind = record.get("type")
                    if kind == "step":
                        yield _parse_step(self.path, number, record)
                    elif kind == "summary":
                        self.summary = record
                    elif kind == "header":
                        raise TraceFormatError(self.path, number, "a second header record")
                    # decision records and record types added later are not pictures' business
        except OSError as exc:
            raise TraceFormatError(self.path, None, f"cannot read the trace ({exc.strerror})") \
                from None
        except UnicodeDecodeError:
            raise TraceFormatError(self.path, None, "not UTF-8 text") from None


def read_trace(path: PathLike) -> Trace:
    """Open ``trace.jsonl``: the header is checked now, the steps stream when iterated.

    Raises :class:`TraceFormatError` (``FILE:LINE: reason``) for a missing or
    empty file, malformed JSON, a missing header or a malformed record.
    """
    return Trace(path)


def frame_at(frames: Iterable[TraceFrame], t: float) -> TraceFrame:
    """The last frame at or before time ``t``; the first frame if ``t`` precedes them all.

    ``frames`` must be in time order, as a trace is; the stream is read only
    up to the first frame after ``t``.
    """
    chosen: TraceFrame | None = None
    for frame in frames:
        if chosen is not None and frame.t > t + _EPS:
            break
        chosen = frame
        if frame.t > t + _EPS:  # t precedes the first frame
            break
    if chosen is None:
        raise PictureError("no step records to pick a frame from")
    return chosen


def sample_frames(frames: Iterable[TraceFrame], every: float, *,
                  last: bool = True) -> Iterator[TraceFrame]:
    """One frame every ``every`` seconds of simulated time, streaming.

    The first frame is yielded, then the first frame at or past each later
    multiple of ``every`` from the first frame's time (a frame is never
    yielded twice, so a gap in the trace skips the multiples it spans). With
    ``last`` the final frame is yielded too, so an animation ends where the
    run ended. ``every <= 0`` yields every frame.
    """
    start: float | None = None
    next_t = -math.inf
    previous: TraceFrame | None = None
    yielded = False
    for frame in frames:
        if start is None:
            start = frame.t
        if every <= 0 or frame.t >= next_t - _EPS:
            yield frame
            yielded = True
            if every > 0:
                cell = math.floor((frame.t - start) / every + _EPS)
                next_t = start + (cell + 1) * every
        else:
            yielded = False
        previous = frame
    if last and previous is not None and not yielded:
        yield previous


@dataclass(frozen=True, slots=True)
class FocusObject:
    """An object of a world model or focused map; ``x``/``y`` None means EveryWhere."""

    id: str
    type: str
    x: float | None
    y: float | None
    attributes: Mapping[str, Any] = field(default_factory=dict)

    @property
    def everywhere(self) -> bool:
        """True for an object located EveryWhere (it has no position to draw)."""
        return self.x is None or self.y is None


@dataclass(frozen=True, slots=True)
class FocusSnapshot:
    """``focus.json``: one robot's world model and focused map at time ``t``."""

    robot: str
    t: float
    pose: tuple[float, float, float]  # x, y, heading (rad)
    world_model: tuple[FocusObject, ...]
    focused_map: tuple[FocusObject, ...]


def read_focus(path: PathLike) -> FocusSnapshot:
    """Read ``focus.json``; a :class:`TraceFormatError` names the file (and line) at fault."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise TraceFormatError(path, None, f"cannot read the focus snapshot ({exc.strerror})") \
            from None
    except UnicodeDecodeError:
        raise TraceFormatError(path, None, "not UTF-8 text") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise TraceFormatError(path, exc.lineno, f"malformed JSON: {exc.msg} "
                               f"(column {exc.colno})") from None
    if not isinstance(doc, dict):
        raise TraceFormatError(path, 1, "the focus snapshot must be a JSON object")
    try:
        pose = _numbers(doc.get("pose"), 3, "pose")
        return FocusSnapshot(
            robot=_str(doc.get("robot"), "robot"),
            t=_num(doc.get("t"), "t"),
            pose=(pose[0], pose[1], pose[2]),
            world_model=_objects(doc.get("world_model"), "world_model"),
            focused_map=_objects(doc.get("focused_map"), "focused_map"),
        )
    except _BadFieldError as exc:
        raise TraceFormatError(path, None, str(exc)) from None


# -- parsing helpers ---------------------------------------------------------------------------
class _BadFieldError(Exception):
    """A field does not follow the format; the caller adds file and line."""


def _json_line(path: Path, number: int, line: str) -> dict[str, Any]:
    try:
        record = json.loads(line)
    except json.JSONDecodeError as exc:
        raise TraceFormatError(path, number, f"malformed JSON: {exc.msg} "
                               f"(column {exc.colno})") from None
    if not isinstance(record, dict):
        raise TraceFormatError(path, number, "each line must be a JSON object, "
                               f"not {type(record).__name__}")
    return record


def _num(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _BadFieldError(f"{what} must be a finite number, not {value!r}")
    return float(value)


def _int(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _BadFieldError(f"{what} must be an integer, not {value!r}")
    return value


def _str(value: Any, what: str) -> str:
    if not isinstance(value, str):
        raise _BadFieldError(f"{what} must be a string, not {value!r}")
    return value


def _opt_str(value: Any, what: str) -> str | None:
    return None if value is None else _str(value, what)


def _list(value: Any, what: str) -> list[Any]:
    if not isinstance(value, list):
        raise _BadFieldError(f"{what} must be a list, not {value!r}")
    return value


def _numbers(value: Any, n: int, what: str) -> list[float]:
    items = _list(value, what)
    if len(items) != n:
        raise _BadFieldError(f"{what} must have {n} numbers, not {len(items)}")
    return [_num(v, f"{what}[{i}]") for i, v in enumerate(items)]


def _parse_header(path: Path, record: Mapping[str, Any]) -> TraceHeader:
    try:
        arena = record.get("arena")
        if not isinstance(arena, dict):
            raise _BadFieldError(f"arena must be an object, not {arena!r}")
        home = _numbers(arena.get("home"), 4, "arena.home")
        focus = record.get("focus", {})
        if not isinstance(focus, dict):
            raise _BadFieldError(f"focus must be an object, not {focus!r}")
        robots = []
        for i, r in enumerate(_list(record.get("robots"), "robots")):
            if not isinstance(r, dict):
                raise _BadFieldError(f"robots[{i}] must be an object, not {r!r}")
            robots.append(RobotInfo(
                id=_str(r.get("id"), f"robots[{i}].id"),
                type=_str(r.get("type", "robot"), f"robots[{i}].type"),
                radius=_num(r.get("radius"), f"robots[{i}].radius"),
                range=_num(r.get("range", 0.0), f"robots[{i}].range"),
                camera_range=_num(r.get("camera_range", 0.0), f"robots[{i}].camera_range"),
                camera_fov=_num(r.get("camera_fov", 0.0), f"robots[{i}].camera_fov"),
            ))
        enabled = focus.get("enabled", True)
        if not isinstance(enabled, bool):
            raise _BadFieldError(f"focus.enabled must be true or false, not {enabled!r}")
        width, height = _num(arena.get("width"), "arena.width"), _num(arena.get("height"),
                                                                       "arena.height")
        if width <= 0 or height <= 0:
            raise _BadFieldError(f"the arena must have a positive size, not {width} x {height}")
        return TraceHeader(
            scenario=_str(record.get("scenario"), "scenario"),
            seed=_int(record.get("seed"), "seed"),
            dt=_num(record.get("dt"), "dt"),
            width=width,
            height=height,
            home=(min(home[0], home[2]), min(home[1], home[3]),
                  max(home[0], home[2]), max(home[1], home[3])),
            item_radius=_num(record.get("item_radius"), "item_radius"),
            support_radius=_num(record.get("support_radius"), "support_radius"),
            robots=tuple(robots),
            focus_enabled=enabled,
            # null: the rule set's strength (a scenario that does not set one)
            focus_strength=_num(1.0 if focus.get("strength") is None else focus["strength"],
                                "focus.strength"),
            items=None if record.get("items") is None else _int(record["items"], "items"),
            raw=record,
        )
    except _BadFieldError as exc:
        raise TraceFormatError(path, 1, f"header: {exc}") from None


def _parse_step(path: Path, number: int, record: Mapping[str, Any]) -> TraceFrame:
    try:
        robots = []
        for i, r in enumerate(_list(record.get("robots"), "robots")):
            what = f"robots[{i}]"
            if not isinstance(r, list) or len(r) != 8:
                raise _BadFieldError(f"{what} must be [id, x, y, heading, held, behaviour, "
                           f"world_model_size, focused_map_size], not {r!r}")
            robots.append(RobotPose(
                _str(r[0], f"{what} id"), _num(r[1], f"{what} x"), _num(r[2], f"{what} y"),
                _num(r[3], f"{what} heading"), _opt_str(r[4], f"{what} held item"),
                _str(r[5], f"{what} behaviour"), _int(r[6], f"{what} world_model_size"),
                _int(r[7], f"{what} focused_map_size")))
        items = []
        for i, it in enumerate(_list(record.get("items"), "items")):
            what = f"items[{i}]"
            if not isinstance(it, list) or len(it) != 4:
                raise _BadFieldError(f"{what} must be [id, x, y, held_by], not {it!r}")
            items.append(ItemState(_str(it[0], f"{what} id"), _num(it[1], f"{what} x"),
                                   _num(it[2], f"{what} y"), _opt_str(it[3], f"{what} held_by")))
        events = tuple(_str(e, f"events[{i}]")
                       for i, e in enumerate(_list(record.get("events", []), "events")))
        stopped = tuple(_str(r, f"stopped[{i}]")
                        for i, r in enumerate(_list(record.get("stopped", []), "stopped")))
        return TraceFrame(tick=_int(record.get("tick"), "tick"), t=_num(record.get("t"), "t"),
                     robots=tuple(robots), items=tuple(items), events=events,
                     delivered=_int(record.get("delivered", 0), "delivered"), stopped=stopped)
    except _BadFieldError as exc:
        raise TraceFormatError(path, number, f"step: {exc}") from None


def _objects(value: Any, what: str) -> tuple[FocusObject, ...]:
    out = []
    for i, obj in enumerate(_list(value, what)):
        where = f"{what}[{i}]"
        if not isinstance(obj, dict):
            raise _BadFieldError(f"{where} must be an object, not {obj!r}")
        x, y = obj.get("x"), obj.get("y")
        attributes = obj.get("attributes", {})
        if not isinstance(attributes, dict):
            raise _BadFieldError(f"{where}.attributes must be an object, not {attributes!r}")
        out.append(FocusObject(
            id=_str(obj.get("id"), f"{where}.id"), type=_str(obj.get("type"), f"{where}.type"),
            x=None if x is None else _num(x, f"{where}.x"),
            y=None if y is None else _num(y, f"{where}.y"),
            attributes=attributes))
    return tuple(out)


# -- drawing: shared -------------------------------------------------------------------------
_DPI = 100.0  # of the PNGs
_ANIMATION_DPI = 72.0  # of animation frames: the same layout, fewer pixels
_ARENA_SIZE = (10.0, 8.0)  # inches
_FOCUS_SIZE = (12.0, 7.0)
_LABEL_FONT = 7.0
_LABEL_PAD = 0.15  # of the white box behind a label, in font sizes
_LINE_SPACING = 1.2  # matplotlib's: baseline to baseline, in heights of "lp" above its baseline
_WALL = "#444444"
_HOME = "#b8e0b8"
_ITEM = "#e69f00"
_STOPPED = "#9a9a9a"  # a robot a stop fault holds
_ME = "#d62728"
_TYPE_COLOURS = ("#0072b2", "#009e73", "#cc79a7", "#56b4e9", "#d55e00", "#f0e442", "#999999")
_OTHER_MARKERS = ("D", "P", "v", "*", "h", "<", ">", "p", "8")
_KNOWN_TYPES: dict[str, tuple[str, str]] = {
    "item": ("o", _ITEM),
    "robot": ("^", "#0072b2"),
    "home": ("s", "#2ca02c"),
    "obstacle": ("X", "#666666"),
    "wall": ("_", "#666666"),
}
_MAX_CENSUS = 12
_MAX_EVENTS = 8


def _new_figure(size: tuple[float, float], dpi: float) -> tuple[Figure, RendererAgg]:
    fig = Figure(figsize=size, dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    return fig, canvas.get_renderer()  # type: ignore[no-untyped-call]


def _save_png(fig: Figure, path: PathLike | None) -> None:
    if path is not None:
        fig.savefig(path, format="png", dpi=fig.dpi, metadata={"Software": None})


def _map_axes(fig: Figure, box: tuple[float, float, float, float],
              extent: tuple[float, float, float, float]) -> Axes:
    """Axes inside ``box`` (inches: left, bottom, max width, max height), top-aligned.

    The axes is sized so that one metre is as long on x as on y: equal aspect
    without leaving it to matplotlib, so the data-to-pixel transform is known
    before drawing and labels can be measured and placed.
    """
    left, bottom, max_w, max_h = box
    x0, y0, x1, y1 = extent
    scale = min(max_w / (x1 - x0), max_h / (y1 - y0))
    w, h = (x1 - x0) * scale, (y1 - y0) * scale
    fw, fh = fig.get_size_inches()
    ax = fig.add_axes((left / fw, (bottom + max_h - h) / fh, w / fw, h / fh))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")
    ax.tick_params(labelsize=8)
    ax.set_xlabel("x (m)", fontsize=9)
    ax.set_ylabel("y (m)", fontsize=9)
    return ax


def _extent(header: TraceHeader, points: Iterable[tuple[float, float]] = ()) -> Rect:
    pad = 0.04 * max(header.width, header.height)
    x0, y0, x1, y1 = 0.0, 0.0, header.width, header.height
    for x, y in points:
        x0, y0, x1, y1 = min(x0, x), min(y0, y), max(x1, x), max(y1, y)
    return x0 - pad, y0 - pad, x1 + pad, y1 + pad


def _type_colours(header: TraceHeader) -> dict[str, str]:
    types = list(dict.fromkeys(spec.type for spec in header.robots))
    return {t: _TYPE_COLOURS[i % len(_TYPE_COLOURS)] for i, t in enumerate(types)}


def _focus_text(header: TraceHeader) -> str:
    if not header.focus_enabled:
        return "focus off"
    return f"focus on (strength {header.focus_strength:g})"


def _short(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _short_key(key: str, limit: int) -> str:
    """A behaviour key cut to ``limit`` characters, keeping a role suffix whole.

    >>> _short_key("BRING-ITEM-TO-HOME@supporter", 20)
    'BRING-ITE…@supporter'
    >>> _short_key("GET-ITEM", 20)
    'GET-ITEM'
    """
    name, at, role = key.rpartition("@")
    if not at or len(key) <= limit or len(role) > limit // 2:
        return _short(key, limit)
    return _short(name, limit - len(role) - 1) + "@" + role


def _overlap(a: Rect, b: Rect) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


# -- the arena (Fig. 4) ------------------------------------------------------------------------
class _Arena:
    """A figure of the arena whose per-step artists are kept and updated, for stills and animations.

    The static parts (axes and ticks, walls, home area, legend) are drawn
    once. :meth:`update` sets the moving artists -- items, support rims,
    links, robots, heading lines, labels and their leader lines, the title
    and the side texts -- to a frame: artists are made the first time an
    item or robot appears and reused after, shown, hidden and moved, never
    cleared. With ``animated`` they are left out of the figure's own draw
    (matplotlib's ``animated`` flag), so :class:`_Blitter` can draw them over
    a cached background.
    """

    def __init__(self, header: TraceHeader, dpi: float, *, animated: bool = False) -> None:
        self.header = header
        self.animated = animated
        self.fig, self.renderer = _new_figure(_ARENA_SIZE, dpi)
        canvas = self.fig.canvas
        assert isinstance(canvas, FigureCanvasAgg)
        self.canvas = canvas
        self.colours = _type_colours(header)
        self.specs = {spec.id: spec for spec in header.robots}
        self.ax = ax = _map_axes(self.fig, (0.7, 0.6, 6.6, 6.5), _extent(header))
        ax.add_patch(Rectangle((0, 0), header.width, header.height, fill=False,
                               edgecolor=_WALL, linewidth=3, zorder=1))
        hx0, hy0, hx1, hy1 = header.home
        ax.add_patch(Rectangle((hx0, hy0), hx1 - hx0, hy1 - hy0, facecolor=_HOME,
                               edgecolor="#5a9a5a", linewidth=1, hatch="//", zorder=0))
        ax.text((hx0 + hx1) / 2, (hy0 + hy1) / 2, "home", ha="center", va="center",
                fontsize=9, color="#2d6a2d", zorder=0.5, gid="home")
        self.legend_artist = self.fig.legend(
            handles=self._legend_handles(), loc="upper left", fontsize=8, title="legend",
            title_fontsize=8.5, bbox_to_anchor=(7.45 / _ARENA_SIZE[0], 7.1 / _ARENA_SIZE[1]),
            frameon=True)
        box = self.legend_artist.get_window_extent(self.renderer)
        self.side_top = box.y0 / self.fig.dpi - 0.15  # inches; census and events go below
        # the moving artists, made once each and updated per frame
        self.map_artists: list[Any] = []  # in the axes, in the order made
        self.items: dict[str, tuple[Circle, Circle]] = {}  # id -> (disc, support rim)
        self.robots: dict[str, Circle] = {}
        self.labels: dict[str, tuple[Text, Line2D]] = {}  # id -> (label, leader line)
        self.links = self._keep(LineCollection([], colors="black", linewidths=1, zorder=2.5))
        self.headings = self._keep(LineCollection([], colors="black", linewidths=1.5, zorder=5))
        # stopped robots (a stop fault): grey, with an x over them
        self.faulted = bool(header.raw.get("faults"))
        self.stopped = self._keep(Line2D([], [], linestyle="", marker="x", markersize=9,
                                         markeredgewidth=2, color="black", zorder=5.5,
                                         gid="stopped"))
        self.omitted = self._keep(Text(0.01, 0.01, "", transform=ax.transAxes, fontsize=7,
                                       color="#555555", gid="labels-omitted", zorder=7))
        # the title's two lines are two texts, laid out as one two-line text would be: the
        # first (fixed during a run) can then be pasted, only the second is drawn anew
        self.title = self._figure_text(0.5, 1 - 0.25 / _ARENA_SIZE[1], ha="center",
                                       fontsize=12, fontweight="bold", gid="title")
        _, lp_h, lp_d = self.renderer.get_text_width_height_descent(
            "lp", self.title.get_fontproperties(), ismath=False)  # type: ignore[no-untyped-call]
        fig_h = float(self.fig.bbox.height)
        baseline = (1 - 0.25 / _ARENA_SIZE[1]) * fig_h - (lp_h - lp_d) * (1 + _LINE_SPACING)
        self.title_time = self._figure_text(0.5, baseline / fig_h, ha="center", va="baseline",
                                            fontsize=12, fontweight="bold", gid="title:time")
        left = 7.45 / _ARENA_SIZE[0]
        self.census = self._figure_text(left, self.side_top / _ARENA_SIZE[1], ha="left",
                                        fontsize=8, family="monospace", gid="census")
        self.events = self._figure_text(left, self.side_top / _ARENA_SIZE[1], ha="left",
                                        fontsize=7, family="monospace", color="#333333",
                                        gid="events")

    def _keep(self, artist: _A) -> _A:
        """Add ``artist`` to the axes as one of the moving artists of the map."""
        artist.set_animated(self.animated)
        if isinstance(artist, Patch):
            self.ax.add_patch(artist)
        elif isinstance(artist, LineCollection):
            self.ax.add_collection(artist)
        elif isinstance(artist, Line2D):
            self.ax.add_line(artist)
        else:
            self.ax.add_artist(artist)
        self.map_artists.append(artist)
        return artist

    def _figure_text(self, x: float, y: float, va: str = "top", **kwargs: Any) -> Text:
        text = self.fig.text(x, y, "", va=va, **kwargs)
        text.set_animated(self.animated)
        return text

    def _legend_handles(self) -> list[Any]:
        handles: list[Any] = [
            Patch(facecolor=_HOME, edgecolor="#5a9a5a", hatch="//", label="home area"),
            Line2D([], [], color=_WALL, linewidth=3, label="wall"),
            Line2D([], [], linestyle="", marker="o", markersize=6, markerfacecolor=_ITEM,
                   markeredgecolor="#7a5500", label="item"),
            Line2D([], [], linestyle="", marker="o", markersize=6, markerfacecolor=_ITEM,
                   markeredgecolor="black", markeredgewidth=2,
                   label="held item, support radius"),
        ]
        for robot_type, colour in self.colours.items():
            handles.append(Line2D([], [], linestyle="", marker="o", markersize=9,
                                  markerfacecolor=colour, markeredgecolor="black",
                                  label=f"robot: {robot_type}"))
        handles.append(Line2D([], [], color="black", linewidth=1.5, label="heading"))
        if self.header.raw.get("faults"):
            handles.append(Line2D([], [], linestyle="", marker="X", markersize=9,
                                  markerfacecolor=_STOPPED, markeredgecolor="black",
                                  label="stopped robot (fault)"))
        return handles

    def _radius(self, robot_id: str) -> float:
        spec = self.specs.get(robot_id)
        return spec.radius if spec else 0.15

    def update(self, frame: TraceFrame) -> None:
        """Set the robots, items, labels, title and side texts to ``frame``."""
        header = self.header
        where = {r.id: r for r in frame.robots}
        links = []
        shown = set()
        for item in frame.items:
            held = item.held_by is not None
            pair = self.items.get(item.id)
            if pair is None:
                pair = (self._keep(Circle((0, 0), header.item_radius, facecolor=_ITEM,
                                          zorder=3)),
                        self._keep(Circle((0, 0), header.support_radius, fill=False,
                                          edgecolor="#777777", linestyle="--", linewidth=0.8,
                                          zorder=2)))
                self.items[item.id] = pair
            disc, rim = pair
            disc.set_center((item.x, item.y))
            disc.set_edgecolor("black" if held else "#7a5500")
            disc.set_linewidth(2 if held else 0.8)
            disc.set_gid(f"item:{item.id}:{'held' if held else 'free'}")
            disc.set_visible(True)
            rim.set_center((item.x, item.y))
            rim.set_visible(held)
            shown.add(item.id)
            if held:
                holder = where.get(item.held_by or "")
                if holder is not None:
                    links.append([(holder.x, holder.y), (item.x, item.y)])
        for item_id, (disc, rim) in self.items.items():
            if item_id not in shown:
                disc.set_visible(False)
                rim.set_visible(False)
        self.links.set_segments(links)
        headings = []
        stopped = set(frame.stopped)
        for r in frame.robots:
            circle = self.robots.get(r.id)
            spec = self.specs.get(r.id)
            colour = self.colours.get(spec.type, "#999999") if spec else "#999999"
            if circle is None:
                circle = self._keep(Circle((0, 0), self._radius(r.id), facecolor=colour,
                                           edgecolor="black", linewidth=0.8, zorder=4,
                                           gid=f"robot:{r.id}"))
                self.robots[r.id] = circle
            circle.set_center((r.x, r.y))
            circle.set_visible(True)
            if self.faulted:
                circle.set_facecolor(_STOPPED if r.id in stopped else colour)
                circle.set_gid(f"robot:{r.id}" + (":stopped" if r.id in stopped else ""))
            tip = 1.8 * self._radius(r.id)
            headings.append([(r.x, r.y),
                             (r.x + tip * math.cos(r.heading), r.y + tip * math.sin(r.heading))])
        for robot_id, circle in self.robots.items():
            if robot_id not in where:
                circle.set_visible(False)
        self.headings.set_segments(headings)
        marked = [r for r in frame.robots if r.id in stopped]
        self.stopped.set_data([r.x for r in marked], [r.y for r in marked])
        self._labels(frame)
        total = header.items if header.items is not None else frame.delivered + len(frame.items)
        self.title.set_text(f"{header.scenario} · seed {header.seed} · {len(frame.robots)} "
                            f"robots · {_focus_text(header)}")
        self.title_time.set_text(f"t = {frame.t:.2f} s · delivered {frame.delivered} of {total}")
        self._side(frame)

    def _label(self, robot_id: str) -> tuple[Text, Line2D]:
        pair = self.labels.get(robot_id)
        if pair is None:
            pair = (self._keep(Text(0, 0, "", fontsize=_LABEL_FONT, ha="left", va="bottom",
                                    zorder=7, gid=f"label:{robot_id}", clip_on=False,
                                    bbox={"boxstyle": f"round,pad={_LABEL_PAD}",
                                          "facecolor": "white", "edgecolor": "none",
                                          "alpha": 0.8})),
                    self._keep(Line2D([], [], color="#888888", linewidth=0.5, zorder=6)))
            self.labels[robot_id] = pair
        return pair

    def _labels(self, frame: TraceFrame) -> None:
        """Label each robot ``id behaviour``, nudged until no two labels overlap."""
        ax, renderer = self.ax, self.renderer
        to_px = ax.transData
        from_px = ax.transData.inverted()
        box = ax.get_window_extent(renderer)
        inside = (box.x0 + 1, box.y0 + 1, box.x1 - 1, box.y1 - 1)
        gap = 2 * _LABEL_PAD * _LABEL_FONT * self.fig.dpi / 72 + 1
        # what a label should rather not cover: other robots' discs, every heading line
        bodies: list[tuple[str, Rect]] = []
        anchors = []
        for r in frame.robots:
            radius = self._radius(r.id)
            cx, cy = (float(v) for v in to_px.transform((r.x, r.y)))
            rp = float(to_px.transform((r.x + radius, r.y))[0]) - cx
            bodies.append((r.id, (cx - rp, cy - rp, cx + rp, cy + rp)))
            c, s = math.cos(r.heading), math.sin(r.heading)
            ends = [(cx + k * rp * c, cy + k * rp * s) for k in (1.0, 1.8)]
            bodies.append(("", (min(e[0] for e in ends), min(e[1] for e in ends),
                                max(e[0] for e in ends), max(e[1] for e in ends))))
            anchors.append((r, cx, cy, rp))
        placed: list[Rect] = []
        omitted = 0
        labelled = set()
        ox, oy = (float(v) for v in to_px.transform((0.0, 0.0)))
        for r, cx, cy, rp in sorted(anchors, key=lambda a: a[0].id):
            artist, leader = self._label(r.id)
            labelled.add(r.id)
            artist.set_text(f"{r.id} {_short_key(r.behaviour, 20)}" if r.behaviour else r.id)
            artist.set_position((0.0, 0.0))
            ext = artist.get_window_extent(renderer)
            w, h = float(ext.width), float(ext.height)
            others = [rect for owner, rect in bodies if owner != r.id]
            spot = _free_spot(cx, cy, rp, w, h, gap, inside, placed, others)
            if spot is None:
                artist.set_text("")
                artist.set_visible(False)
                leader.set_visible(False)
                omitted += 1
                continue
            x0, y0, ring = spot
            # the text's own extent may start a little off its anchor: shift by the difference,
            # and put the anchor on a whole pixel (moving the label less than half a pixel, well
            # within the gap), so an animation can paste a label it has drawn before
            px, py = from_px.transform((round(x0 - (float(ext.x0) - ox)),
                                        round(y0 - (float(ext.y0) - oy))))
            artist.set_position((float(px), float(py)))
            artist.set_visible(True)
            placed.append((x0 - gap / 2, y0 - gap / 2, x0 + w + gap / 2, y0 + h + gap / 2))
            if ring > 0:  # moved away: a leader line from the disc to the label
                lx, ly = min(max(cx, x0), x0 + w), min(max(cy, y0), y0 + h)
                d = math.hypot(lx - cx, ly - cy) or 1.0
                start = (cx + (lx - cx) * rp / d, cy + (ly - cy) * rp / d)
                leader.set_data(*zip(from_px.transform(start), from_px.transform((lx, ly)),
                                     strict=True))
                leader.set_visible(True)
            else:
                leader.set_visible(False)
        for robot_id, (artist, leader) in self.labels.items():
            if robot_id not in labelled:
                artist.set_text("")
                artist.set_visible(False)
                leader.set_visible(False)
        self.omitted.set_text(f"{omitted} labels left out (no room)" if omitted else "")

    def _side(self, frame: TraceFrame) -> None:
        census = Counter(r.behaviour or "(none)" for r in frame.robots)
        rows = [f"{n:>3}  {_short_key(b, 30)}" for b, n in
                sorted(census.items(), key=lambda kv: (-kv[1], kv[0]))]
        if len(rows) > _MAX_CENSUS:
            rows = [*rows[: _MAX_CENSUS - 1], f"     … {len(rows) - _MAX_CENSUS + 1} more"]
        text = "active behaviours\n" + "\n".join(rows or ["(no robots)"])
        if text != self.census.get_text() or not self.events.get_text():
            self.census.set_text(text)
            ext = self.census.get_window_extent(self.renderer)
            top = ext.y0 / self.fig.dpi - 0.2
            self.events.set_y(top / _ARENA_SIZE[1])
        events = [_short(e, 34) for e in frame.events[:_MAX_EVENTS]]
        if len(frame.events) > _MAX_EVENTS:
            events.append(f"… {len(frame.events) - _MAX_EVENTS} more")
        self.events.set_text("events at this step\n" + "\n".join(events or ["(none)"]))

    def drawn_map_artists(self) -> list[Any]:
        """The visible artists of the map in drawing order: by zorder, then as made."""
        return sorted((a for a in self.map_artists if a.get_visible()),
                      key=lambda a: a.get_zorder())


_RINGS = 24  # how far out (in label heights) a label may move before it is left out
#: Directions to try around a robot: upper right first, then alternately either side of it.
_ANGLES = (math.pi / 4,
           *(math.pi / 4 + s * j * math.pi / 8 for j in range(1, 8) for s in (1, -1)),
           math.pi / 4 + math.pi)


def _free_spot(cx: float, cy: float, rp: float, w: float, h: float, gap: float, inside: Rect,
               placed: Sequence[Rect], bodies: Sequence[Rect]) -> tuple[float, float, int] | None:
    """Lower-left corner (pixels) and ring of the nearest free spot for a ``w`` x ``h`` label.

    Candidates lie on rings around the robot, the first touching its disc,
    each further out by one label height, 16 directions per ring starting at
    the upper right. A spot must stay inside the axes and overlap no label
    already placed; the first one that also overlaps none of ``bodies``
    (other robots, heading lines) wins, else the first one that overlaps only
    bodies, else there is no room.
    """
    fallback: tuple[float, float, int] | None = None
    angles = _ANGLES
    for ring in range(_RINGS):
        d = rp + gap + ring * h
        for a in angles:
            c, s = math.cos(a), math.sin(a)
            x0 = cx + d * c - w * (1 - c) / 2
            y0 = cy + d * s - h * (1 - s) / 2
            rect = (x0 - gap / 2, y0 - gap / 2, x0 + w + gap / 2, y0 + h + gap / 2)
            if not (inside[0] <= x0 and x0 + w <= inside[2]
                    and inside[1] <= y0 and y0 + h <= inside[3]):
                continue
            if any(_overlap(rect, p) for p in placed):
                continue
            if not any(_overlap(rect, body) for body in bodies):
                return x0, y0, ring
            if fallback is None:
                fallback = (x0, y0, ring)
    return fallback


def draw_arena(header: TraceHeader, frame: TraceFrame, path: PathLike | None = None) -> Figure:
    """A top-down snapshot of the arena at ``frame`` (the paper's Fig. 4); PNG to ``path``.

    Shows the walls, the shaded home area, the items (held ones rimmed, linked
    to their holder, with the support radius dashed), the robots as discs of
    their radius coloured by type with a heading line, a label per robot
    (id and active behaviour, never overlapping another label), a legend, the
    count of robots per active behaviour and the step's events. The title
    gives the scenario, seed, team size, focus setting, ``t`` and the
    delivered count. Axes are in metres with equal aspect.
    """
    arena = _Arena(header, _DPI)
    arena.update(frame)
    _save_png(arena.fig, path)
    return arena.fig


# -- the map focus (Fig. 5) --------------------------------------------------------------------
def _markers(types: Iterable[str]) -> dict[str, tuple[str, str]]:
    present = set(types)
    out = {t: _KNOWN_TYPES[t] for t in sorted(present & _KNOWN_TYPES.keys())}
    others = sorted(present - _KNOWN_TYPES.keys())
    palette = ("#9467bd", "#8c564b", "#17becf", "#bcbd22", "#e377c2", "#7f7f7f")
    for i, t in enumerate(others):
        out[t] = (_OTHER_MARKERS[i % len(_OTHER_MARKERS)], palette[i % len(palette)])
    return out


def _everywhere_text(objects: Sequence[FocusObject]) -> str:
    counts = Counter(o.type for o in objects if o.everywhere)
    total = sum(counts.values())
    if not total:
        return "EveryWhere (no position): none"
    parts = ", ".join(f"{t} {n}" for t, n in sorted(counts.items()))
    return f"EveryWhere (no position): {total}\n{parts}"


def draw_focus(header: TraceHeader, snapshot: FocusSnapshot,
               path: PathLike | None = None) -> Figure:
    """One robot's world model beside its focused map (the paper's Fig. 5); PNG to ``path``.

    Both panels share the same axes (the arena, widened to every object), so
    what the focus dropped is where it was on the left and missing on the
    right. Objects are drawn by type, each type its own marker and colour; in
    the world-model panel an object not in the focused map is hollow. The
    robot's pose (a red disc with a heading line) and its camera's field of
    view are drawn in both. EveryWhere objects (communications, intentions)
    have no position, so a box under each panel counts them by type. Panel
    titles give the object counts.
    """
    fig, _ = _new_figure(_FOCUS_SIZE, _DPI)
    points = [(o.x, o.y) for o in (*snapshot.world_model, *snapshot.focused_map)
              if o.x is not None and o.y is not None]
    points.append(snapshot.pose[:2])
    extent = _extent(header, points)
    markers = _markers(o.type for o in (*snapshot.world_model, *snapshot.focused_map))
    focused_ids = {o.id for o in snapshot.focused_map}
    spec = header.robot(snapshot.robot)
    panels = (("world_model", "world model", snapshot.world_model, 0.8),
              ("focused_map", "focused map", snapshot.focused_map, 6.6))
    for key, name, objects, left in panels:
        ax = _map_axes(fig, (left, 1.9, 5.0, 4.3), extent)
        ax.add_patch(Rectangle((0, 0), header.width, header.height, fill=False,
                               edgecolor="#bbbbbb", linewidth=1.5, zorder=0))
        placed = [o for o in objects if not o.everywhere]
        for obj_type in sorted({o.type for o in placed}):
            marker, colour = markers[obj_type]
            of_type = [o for o in placed if o.type == obj_type]
            groups = (("in", [o for o in of_type if key == "focused_map" or o.id in focused_ids]),
                      ("out", [o for o in of_type if key != "focused_map"
                               and o.id not in focused_ids]))
            for state, chosen in groups:
                if not chosen:
                    continue
                hollow = state == "out"
                xs = [o.x if o.x is not None else math.nan for o in chosen]
                ys = [o.y if o.y is not None else math.nan for o in chosen]
                ax.scatter(xs, ys, s=40, marker=marker,
                           facecolors="none" if hollow else colour,
                           edgecolors=colour if hollow else "black",
                           linewidths=1.2 if hollow else 0.5, zorder=3,
                           gid=f"objects:{key}:{obj_type}:{state}")
        x, y, heading = snapshot.pose
        radius = spec.radius if spec else 0.15
        if spec and spec.camera_range > 0 and spec.camera_fov > 0:
            deg = math.degrees(heading)
            ax.add_patch(Wedge((x, y), spec.camera_range, deg - spec.camera_fov / 2,
                               deg + spec.camera_fov / 2, facecolor=_ME, alpha=0.07,
                               edgecolor="none", zorder=1))
        ax.add_patch(Circle((x, y), radius, facecolor=_ME, edgecolor="black", zorder=4,
                            gid=f"pose:{key}"))
        ax.plot([x, x + 2 * radius * math.cos(heading)], [y, y + 2 * radius * math.sin(heading)],
                color="black", linewidth=1.5, zorder=5)
        ax.set_title(f"{name}: {len(objects)} objects ({len(placed)} placed, "
                     f"{len(objects) - len(placed)} EveryWhere)", fontsize=10, gid=f"panel:{key}")
        fw, fh = _FOCUS_SIZE
        fig.text(left / fw, 1.3 / fh, _everywhere_text(objects), ha="left", va="top",
                 fontsize=8, gid=f"everywhere:{key}",
                 bbox={"boxstyle": "round,pad=0.4", "facecolor": "#f4f4f4",
                       "edgecolor": "#bbbbbb"})
    drawn = {o.type for o in (*snapshot.world_model, *snapshot.focused_map) if not o.everywhere}
    handles: list[Any] = [Line2D([], [], linestyle="", marker=m, markersize=7,
                                 markerfacecolor=c, markeredgecolor="black", label=t)
                          for t, (m, c) in sorted(markers.items()) if t in drawn]
    handles += [
        Line2D([], [], linestyle="", marker="o", markersize=7, markerfacecolor="none",
               markeredgecolor="#555555", label="not in the focused map"),
        Line2D([], [], linestyle="", marker="o", markersize=9, markerfacecolor=_ME,
               markeredgecolor="black", label=f"{snapshot.robot} (this robot)"),
        Patch(facecolor=_ME, alpha=0.15, label="camera field of view"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 6), fontsize=8,
               frameon=False, bbox_to_anchor=(0.5, 0.01))
    fig.text(0.5, 1 - 0.2 / _FOCUS_SIZE[1],
             f"map focus of {snapshot.robot} at t = {snapshot.t:.2f} s · {header.scenario} · "
             f"{_focus_text(header)}", ha="center", va="top", fontsize=12, fontweight="bold",
             gid="title")
    _save_png(fig, path)
    return fig


# -- animations --------------------------------------------------------------------------------
class _Blitter:
    """Draws frames of an animated :class:`_Arena` over a background rendered once.

    The first draw renders the static parts (the moving artists are
    ``animated``, so the figure's own draw leaves them out) and keeps the
    pixels; each frame then restores them and draws only the moving artists
    on the canvas. The canvas then holds the frame, as a full redraw would
    have drawn it.
    """

    def __init__(self, arena: _Arena) -> None:
        self.arena = arena
        self.canvas = arena.canvas
        self.canvas.draw()  # type: ignore[no-untyped-call]
        self.background = self.canvas.copy_from_bbox(arena.fig.bbox)  # type: ignore[no-untyped-call]

        self.sprites = _TextSprites(arena.canvas, arena.fig.dpi)

    def draw(self, frame: TraceFrame) -> None:
        arena = self.arena
        arena.update(frame)
        self.canvas.restore_region(self.background)  # type: ignore[no-untyped-call]
        renderer = arena.renderer
        for artist in arena.drawn_map_artists():
            if isinstance(artist, Text):
                self.sprites.draw(artist, renderer)
            else:
                artist.draw(renderer)
        for text in (arena.title, arena.title_time, arena.census, arena.events):
            self.sprites.draw(text, renderer)


class _TextSprites:
    """Texts drawn once and pasted after: a text's pixels kept by gid kind, string and phase.

    Rendering glyphs is most of the cost of a frame, and most texts of an
    animation come back unchanged (labels, census, events), so the first
    time a text is drawn it is rendered on a transparent scratch canvas and
    its pixels are kept; later it is pasted with ``draw_image`` at the same
    sub-pixel phase of its anchor (1/64 pixel), so the pixels are those a
    direct draw gives. At most ``limit`` sprites are kept, the least
    recently used dropped first.
    """

    def __init__(self, canvas: FigureCanvasAgg, dpi: float, limit: int = 512) -> None:
        width, height = canvas.get_width_height()
        self.scratch = RendererAgg(width, height, dpi)  # type: ignore[no-untyped-call]
        self.limit = limit
        self.kept: dict[tuple[str, str, int, int], tuple[npt.NDArray[np.uint8], int, int]] = {}

    def draw(self, text: Text, renderer: RendererAgg) -> None:
        content = text.get_text()
        if not content or not text.get_visible():
            return
        ax, ay = text.get_transform().transform(text.get_unitless_position())
        qx, qy = round(float(ax) * 64), round(float(ay) * 64)
        ix, iy = qx // 64, qy // 64
        key = ((text.get_gid() or "").partition(":")[0], content, qx % 64, qy % 64)
        sprite = self.kept.pop(key, None)
        if sprite is None:
            sprite = self._render(text, ix, iy)
            if len(self.kept) >= self.limit:
                del self.kept[next(iter(self.kept))]
        self.kept[key] = sprite  # last: the most recently used
        pixels, dx, dy = sprite
        if pixels.size:
            gc = renderer.new_gc()
            renderer.draw_image(gc, ix + dx, iy + dy, pixels)
            gc.restore()

    def _render(self, text: Text, ix: int, iy: int) -> tuple[npt.NDArray[np.uint8], int, int]:
        scratch = self.scratch
        scratch.clear()  # type: ignore[no-untyped-call]
        text.draw(scratch)
        box = text.get_window_extent(scratch)
        patch = text.get_bbox_patch()
        if patch is not None:
            box = Bbox.union([box, patch.get_window_extent(scratch)])
        height = int(scratch.height)
        x0, y0 = max(math.floor(box.x0) - 2, 0), max(math.floor(box.y0) - 2, 0)
        x1 = min(math.ceil(box.x1) + 2, int(scratch.width))
        y1 = min(math.ceil(box.y1) + 2, height)
        rgba = np.asarray(scratch.buffer_rgba())  # type: ignore[no-untyped-call]
        # draw_image takes rows bottom up, the buffer holds them top down
        pixels = rgba[height - y1:height - y0, x0:x1][::-1].copy() if x1 > x0 and y1 > y0 \
            else np.zeros((0, 0, 4), np.uint8)
        return pixels, x0 - ix, y0 - iy


class _CanvasGifWriter(PillowWriter):
    """PillowWriter taking each frame from the canvas as drawn (no savefig, which redraws
    everything), kept as a 256-colour image: a quarter of the memory of RGB.

    The first frame's palette (an octree of its colours) is every frame's:
    mapping to a fixed palette is several times faster than making one, and
    the GIF's colours do not flicker from frame to frame.
    """

    def __init__(self, canvas: FigureCanvasAgg, fps: int) -> None:
        super().__init__(fps=fps)
        self.canvas = canvas

    def grab_frame(self, **savefig_kwargs: Any) -> None:
        frames: list[Image.Image] = self._frames  # type: ignore[attr-defined]
        rgb = Image.frombuffer("RGBA", self.canvas.get_width_height(),
                               self.canvas.buffer_rgba(),  # type: ignore[no-untyped-call]
                               "raw", "RGBA", 0, 1).convert("RGB")
        if not frames:  # the first frame's 256 colours (it shows the legend) serve them all
            frames.append(rgb.quantize(colors=256, method=Image.Quantize.FASTOCTREE))
        else:
            frames.append(rgb.quantize(palette=frames[0], dither=Image.Dither.NONE))


class _CanvasFFMpegWriter(FFMpegWriter):
    """FFMpegWriter piping each frame's RGBA pixels from the canvas as drawn."""

    def __init__(self, canvas: FigureCanvasAgg, fps: int) -> None:
        super().__init__(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
        self.canvas = canvas

    def grab_frame(self, **savefig_kwargs: Any) -> None:
        rgba = bytes(self.canvas.buffer_rgba())  # type: ignore[no-untyped-call]
        self._proc.stdin.write(rgba)  # type: ignore[attr-defined]


def _ffmpeg_available() -> bool:
    return bool(FFMpegWriter.isAvailable())


def check_animation(path: PathLike) -> None:
    """Raise :class:`PictureError` now if an animation cannot be written to
    ``path`` (a suffix other than ``.gif``/``.mp4``, an MP4 without ffmpeg):
    ``mapfocus run --animate`` asks before the run, not after it.

    >>> check_animation("out/arena.gif")
    >>> check_animation("out/arena.avi")
    Traceback (most recent call last):
    ...
    mapfocus.viz.arena.PictureError: out/arena.avi: an animation is a .gif or an .mp4, not '.avi'
    """
    _animation_kind(Path(path))


def _animation_kind(path: Path) -> Literal["gif", "mp4"]:
    suffix = path.suffix.lower()
    if suffix == ".gif":
        return "gif"
    if suffix == ".mp4":
        if not _ffmpeg_available():
            raise PictureError(f"{path}: an MP4 needs ffmpeg, which is not on PATH; "
                               "write a .gif instead, or install ffmpeg")
        return "mp4"
    raise PictureError(f"{path}: an animation is a .gif or an .mp4, not {suffix or 'no suffix'!r}")


def animate(header: TraceHeader, frames: Iterable[TraceFrame], path: PathLike,
            fps: int = 10) -> Path:
    """Write the arena snapshot of each of ``frames`` as one animation; returns ``path``.

    ``.gif`` is written with Pillow; ``.mp4`` with ffmpeg, and only if ffmpeg
    is on PATH -- otherwise :class:`PictureError` says to use ``.gif`` or
    install ffmpeg, before anything is drawn. ``frames`` is consumed once,
    streaming (pass :func:`sample_frames` of a trace to bound the length);
    frames are drawn at a lower dpi than the PNGs but with the same layout,
    blitted over a background drawn once (see :class:`_Blitter`), so the
    same frames give the same bytes.
    """
    out = Path(path)
    kind = _animation_kind(out)
    if fps <= 0:
        raise PictureError(f"fps must be positive, not {fps}")
    iterator = iter(frames)
    first = next(iterator, None)
    if first is None:
        raise PictureError(f"{out}: no frames to animate")
    arena = _Arena(header, _ANIMATION_DPI, animated=True)
    blitter = _Blitter(arena)
    writer: PillowWriter | FFMpegWriter = (
        _CanvasGifWriter(arena.canvas, fps) if kind == "gif" else
        _CanvasFFMpegWriter(arena.canvas, fps))
    with writer.saving(arena.fig, str(out), dpi=_ANIMATION_DPI):
        for frame in itertools.chain((first,), iterator):
            blitter.draw(frame)
            writer.grab_frame()
    return out


# -- everything from an output directory ----------------------------------------------------
def write_pictures(out_dir: PathLike, *, animation: Literal["gif", "mp4"] | None = None,
                   at: float | None = None,
                   max_frames: int = MAX_ANIMATION_FRAMES) -> list[Path]:
    """Draw the pictures of the run whose ``trace.jsonl`` and ``focus.json`` are in ``out_dir``.

    Writes ``arena.png`` (the last step, or the step at or before time
    ``at``), ``focus.png`` and, if ``animation`` is ``"gif"`` or ``"mp4"``,
    ``arena.gif``/``arena.mp4`` sampled evenly in simulated time so that it
    has at most ``max_frames`` frames (first and last step included). Returns
    the paths written, in that order. The trace is streamed: one pass for the
    snapshot and the run's duration, one more for the animation.
    """
    out = Path(out_dir)
    if animation not in (None, "gif", "mp4"):
        raise PictureError(f"animation must be 'gif', 'mp4' or None, not {animation!r}")
    if max_frames < 2:
        raise PictureError(f"max_frames must be at least 2, not {max_frames}")
    movie = out / f"arena.{animation}" if animation else None
    if movie is not None:
        _animation_kind(movie)  # fail before drawing anything
    trace = read_trace(out / "trace.jsonl")
    snapshot = read_focus(out / "focus.json")
    first: TraceFrame | None = None
    last: TraceFrame | None = None
    chosen: TraceFrame | None = None
    for frame in trace:
        if first is None:
            first = frame
        last = frame
        if at is not None and (chosen is None or frame.t <= at + _EPS):
            chosen = frame
    if first is None or last is None:
        raise TraceFormatError(trace.path, None, "no step records to draw")
    written = [out / "arena.png", out / "focus.png"]
    draw_arena(trace.header, chosen if at is not None and chosen else last, written[0])
    draw_focus(trace.header, snapshot, written[1])
    if movie is not None:
        every = (last.t - first.t) / (max_frames - 2)
        animate(trace.header, sample_frames(trace, every), movie)
        written.append(movie)
    return written


# -- the old names, for one release ------------------------------------------------------------
#: Names this module had in 0.1, and what they are called now: the old ones clashed with
#: :class:`mapfocus.model.robotstate.RobotState` and with ``RobotSpec`` and ``Frame`` of
#: :mod:`mapfocus.sim.kinematic`, which are other things.
_RENAMED = {"Frame": "TraceFrame", "RobotSpec": "RobotInfo", "RobotState": "RobotPose"}

if not TYPE_CHECKING:  # mypy is not told, so that a use of an old name fails type checking
    def __getattr__(name: str) -> Any:
        """An old name still works, with a DeprecationWarning that says the new one (PEP 562)."""
        new = _RENAMED.get(name)
        if new is None:
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
        warnings.warn(f"{__name__}.{name} is deprecated and will be removed in the next "
                      f"release; use {__name__}.{new}", DeprecationWarning, stacklevel=2)
        return globals()[new]
