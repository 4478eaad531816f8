"""Pictures of a run (mapfocus.viz.arena), drawn from synthetic trace and focus files.

The files follow the format ``mapfocus run --out DIR`` writes: a header line,
step records with decision records interleaved, a summary last; and a focus
snapshot of one robot.
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.text import Text
from PIL import Image

from mapfocus.errors import MapFocusError
from mapfocus.viz import arena as pictures
from mapfocus.viz.arena import PictureError, RobotPose, TraceFormatError, TraceFrame


# -- synthetic runs ----------------------------------------------------------------------------
def _header(n_robots: int, *, width: float = 10.0, height: float = 10.0) -> dict[str, Any]:
    return {
        "type": "header", "scenario": "foraging", "seed": 1, "dt": 0.05,
        "arena": {"width": width, "height": height, "home": [0.0, 0.0, 2.0, 2.0]},
        "item_radius": 0.1, "support_radius": 1.0,
        "robots": [{"id": f"r{i}", "type": "forager" if i % 3 else "scout", "radius": 0.15,
                    "range": 1.0, "camera_range": 3.0, "camera_fov": 120.0}
                   for i in range(n_robots)],
        "focus": {"enabled": True, "strength": 1.0},
    }


_BEHAVIOURS = ("GET-ITEM", "NEGOTIATE", "BRING-ITEM-TO-HOME", "")


def _step(tick: int, n_robots: int, n_items: int, *, dt: float = 0.05,
          spread: float = 8.0) -> dict[str, Any]:
    """Robots circling the arena centre, item i0 held by r0 with r1 near it."""
    t = round(tick * dt, 6)
    robots = []
    for i in range(n_robots):
        a = 2 * math.pi * i / max(n_robots, 1) + 0.2 * t
        radius = spread / 2 * (0.3 + 0.7 * ((i * 7) % 10) / 10)
        x, y = 5 + radius * math.cos(a), 5 + radius * math.sin(a)
        robots.append([f"r{i}", round(x, 4), round(y, 4), round(a + math.pi / 2, 4),
                       "i0" if i == 0 and n_items else None, _BEHAVIOURS[i % 4], 10 + i, 3 + i])
    items = []
    for j in range(n_items):
        if j == 0 and robots:
            items.append(["i0", robots[0][1] + 0.2, robots[0][2], "r0"])
        else:
            items.append([f"i{j}", 1.0 + (j * 1.3) % 8, 1.5 + (j * 2.1) % 7, None])
    events = [f"send r{tick % max(n_robots, 1)}#{tick} help_call to *"] if tick % 3 == 0 else []
    return {"type": "step", "tick": tick, "t": t, "robots": robots, "items": items,
            "events": events, "delivered": tick // 50}


def _write_trace(out: Path, *, steps: int = 20, n_robots: int = 4, n_items: int = 5,
                 **header: Any) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    lines = [_header(n_robots, **header)]
    for tick in range(steps):
        lines.append(_step(tick, n_robots, n_items))
        lines.append({"type": "decision", "t": tick * 0.05, "robot": "r0", "state": "searching",
                      "behaviour": "GET-ITEM", "role": None, "rule": 1, "fired": None,
                      "conditions": {"holding": False}})
    lines.append({"type": "summary", "delivered": 2, "completion_s": None})
    path = out / "trace.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in lines), encoding="utf-8")
    return path


def _focus_doc() -> dict[str, Any]:
    def obj(oid: str, kind: str, x: float | None, y: float | None) -> dict[str, Any]:
        return {"id": oid, "type": kind, "x": x, "y": y}

    world = [obj(f"i{j}", "item", 1.0 + j, 2.0 + (j % 3)) for j in range(6)]
    world += [obj(f"r{k}", "robot", 6.0 + k * 0.5, 7.0) for k in range(1, 4)]
    world += [obj("home", "home", 1.0, 1.0)]
    world += [obj(f"r{k}#{k}", "communication", None, None) for k in range(1, 4)]
    world += [obj("r2:intent", "intention", None, None)]
    world += [{**obj("p1", "puddle", 8.0, 2.0), "attributes": {"depth": 0.1}}]
    keep = {"i0", "i1", "r1", "home", "r1#1", "r2#2", "r2:intent"}
    return {"robot": "r0", "t": 12.5, "pose": [2.0, 2.5, 0.7], "world_model": world,
            "focused_map": [o for o in world if o["id"] in keep]}


def _write_focus(out: Path, doc: dict[str, Any] | None = None) -> Path:
    path = out / "focus.json"
    path.write_text(json.dumps(doc or _focus_doc(), indent=1), encoding="utf-8")
    return path


def _texts(fig: Figure, prefix: str = "") -> dict[str, Any]:
    """Window extents of the figure's non-empty texts whose gid starts with ``prefix``."""
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    fig.canvas.draw()
    out = {}
    for text in fig.findobj(Text):
        gid = text.get_gid()
        if gid and gid.startswith(prefix) and text.get_text():
            assert gid not in out, f"two texts with gid {gid}"
            out[gid] = text.get_window_extent(renderer)
    return out


def _text(fig: Figure, gid: str) -> str:
    found = [t.get_text() for t in fig.findobj(Text) if t.get_gid() == gid]
    assert len(found) == 1, f"{len(found)} texts with gid {gid}"
    return found[0]


# -- reading -----------------------------------------------------------------------------------
def test_read_trace_streams_steps_and_skips_decisions(tmp_path: Path) -> None:
    trace = pictures.read_trace(_write_trace(tmp_path, steps=12, n_robots=3))
    h = trace.header
    assert (h.scenario, h.seed, h.dt, h.width, h.home) == ("foraging", 1, 0.05, 10.0,
                                                           (0.0, 0.0, 2.0, 2.0))
    assert [r.id for r in h.robots] == ["r0", "r1", "r2"] and h.robot("r1") is not None
    assert h.focus_enabled and h.focus_strength == 1.0
    assert trace.summary is None  # not read yet
    frames = list(trace)
    assert [f.tick for f in frames] == list(range(12))
    assert frames[0].robots[0] == RobotPose("r0", frames[0].robots[0].x, frames[0].robots[0].y,
                                            frames[0].robots[0].heading, "i0", "GET-ITEM", 10, 3)
    assert frames[0].items[0].held_by == "r0" and frames[0].items[1].held_by is None
    assert frames[3].events == ("send r0#3 help_call to *",)
    assert trace.summary == {"type": "summary", "delivered": 2, "completion_s": None}
    assert len(list(trace)) == 12  # a second pass reads the file again


def test_frame_at_picks_the_last_step_at_or_before_t(tmp_path: Path) -> None:
    trace = pictures.read_trace(_write_trace(tmp_path, steps=20))
    assert pictures.frame_at(trace, 0.3).tick == 6
    assert pictures.frame_at(trace, 0.32).tick == 6
    assert pictures.frame_at(trace, 0.349).tick == 6
    assert pictures.frame_at(trace, 0.35 - 1e-12).tick == 7  # float noise is not a step off
    assert pictures.frame_at(trace, -5).tick == 0  # before the first step: the first
    assert pictures.frame_at(trace, 1e9).tick == 19  # after the last: the last
    with pytest.raises(PictureError):
        pictures.frame_at([], 1.0)


def test_sample_frames_every_k_seconds_keeps_first_and_last() -> None:
    frames = [TraceFrame(tick=i, t=i * 0.05, robots=(), items=(), events=(), delivered=0)
              for i in range(101)]  # 0 .. 5 s
    assert [f.tick for f in pictures.sample_frames(frames, 1.0)] == [0, 20, 40, 60, 80, 100]
    assert [f.tick for f in pictures.sample_frames(frames, 1.5)] == [0, 30, 60, 90, 100]
    assert [f.tick for f in pictures.sample_frames(frames, 1.5, last=False)] == [0, 30, 60, 90]
    assert len(list(pictures.sample_frames(frames, 0))) == 101
    gappy = [frames[0], frames[1], frames[70], frames[71]]  # a gap spans several multiples
    assert [f.tick for f in pictures.sample_frames(gappy, 1.0)] == [0, 70, 71]


@pytest.mark.parametrize(("lines", "line", "words"), [
    (["HEADER", "STEP", "{not json", "STEP"], 3, "malformed JSON"),
    (["STEP", "STEP"], 1, "missing header"),
    (["[1, 2]"], 1, "JSON object"),
    ([""], 1, "empty trace"),
    (["HEADER", "HEADER"], 2, "second header"),
    (["HEADER", "STEP", '{"type": "step", "tick": 1, "t": 0.1, "robots": [["r0", 1, 2]], '
      '"items": []}'], 3, "robots[0] must be [id, x, y"),
    (["HEADER", '{"type": "step", "tick": 1, "t": "soon", "robots": [], "items": []}'], 2,
     "t must be a finite number"),
    (['{"type": "header", "scenario": "foraging", "seed": 1, "dt": 0.05}'], 1, "header: arena"),
])
def test_malformed_traces_name_file_and_line(tmp_path: Path, lines: list[str], line: int,
                                             words: str) -> None:
    good = {"HEADER": json.dumps(_header(2)), "STEP": json.dumps(_step(0, 2, 1))}
    path = tmp_path / "trace.jsonl"
    path.write_text("".join(good.get(x, x) + "\n" for x in lines), encoding="utf-8")
    with pytest.raises(TraceFormatError) as info:
        list(pictures.read_trace(path))
    assert str(info.value).startswith(f"{path}:{line}: ")
    assert words in str(info.value)
    assert info.value.line == line and isinstance(info.value, MapFocusError)


def test_a_missing_trace_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(TraceFormatError, match=r"trace\.jsonl: cannot read the trace"):
        pictures.read_trace(tmp_path / "trace.jsonl")


def test_read_focus_and_its_errors(tmp_path: Path) -> None:
    snap = pictures.read_focus(_write_focus(tmp_path))
    assert snap.robot == "r0" and snap.t == 12.5 and snap.pose == (2.0, 2.5, 0.7)
    assert len(snap.world_model) == 15 and len(snap.focused_map) == 7
    assert sum(o.everywhere for o in snap.world_model) == 4
    assert snap.world_model[-1].attributes == {"depth": 0.1}
    bad = tmp_path / "bad.json"
    bad.write_text('{\n "robot": "r0",\n "t": oops\n}', encoding="utf-8")
    with pytest.raises(TraceFormatError, match=r"bad\.json:3: malformed JSON"):
        pictures.read_focus(bad)
    doc = _focus_doc()
    doc["world_model"][0]["x"] = "left"
    with pytest.raises(TraceFormatError, match=r"world_model\[0\]\.x must be a finite number"):
        pictures.read_focus(_write_focus(tmp_path, doc))


# -- the arena ---------------------------------------------------------------------------------
def test_arena_png_is_written_titled_and_repeatable(tmp_path: Path) -> None:
    trace = pictures.read_trace(_write_trace(tmp_path, steps=60, n_robots=4, n_items=5))
    frame = pictures.frame_at(trace, 100)
    fig = pictures.draw_arena(trace.header, frame, tmp_path / "a.png")
    pictures.draw_arena(trace.header, frame, tmp_path / "b.png")
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    with Image.open(tmp_path / "a.png") as im:
        assert im.format == "PNG" and im.size == (1000, 800)
    assert "foraging" in _text(fig, "title") and "seed 1" in _text(fig, "title")
    assert _text(fig, "title:time") == "t = 2.95 s · delivered 1 of 6"  # no item count: 1 + 5
    boxes = _texts(fig, "title")
    assert boxes["title"].y0 > boxes["title:time"].y1 - 2  # two lines, the time below
    assert {t.get_gid() for t in fig.findobj(Text) if (t.get_gid() or "").startswith("label:")} \
        == {"label:r0", "label:r1", "label:r2", "label:r3"}
    assert _text(fig, "label:r1") == "r1 NEGOTIATE" and _text(fig, "label:r3") == "r3"
    gids = {a.get_gid() for a in fig.axes[0].patches}
    assert {"item:i0:held", "item:i1:free", "robot:r0"} <= gids
    assert "2  GET-ITEM" not in _text(fig, "census") and "1  NEGOTIATE" in _text(fig, "census")


def test_labels_in_a_crowded_arena_never_overlap(tmp_path: Path) -> None:
    header = pictures.read_trace(_write_trace(tmp_path, steps=1, n_robots=1)).header
    header = pictures.TraceHeader(**{**{f: getattr(header, f) for f in
                                        header.__dataclass_fields__},
                                     "robots": tuple(pictures.RobotInfo(
                                         f"r{i}", "forager", 0.15, 1.0, 3.0, 120.0)
                                         for i in range(30))})
    robots = tuple(RobotPose(f"r{i}", 4.0 + 0.35 * (i % 6), 4.0 + 0.35 * (i // 6), 0.0, None,
                             "BRING-ITEM-TO-HOME@supporter", 5, 2) for i in range(30))
    frame = TraceFrame(tick=0, t=0.0, robots=robots, items=(), events=(), delivered=0)
    fig = pictures.draw_arena(header, frame)
    boxes = _texts(fig, "label:")
    assert len(boxes) == 30, "every robot labelled"
    for (a, ba), (b, bb) in itertools.combinations(boxes.items(), 2):
        assert not ba.overlaps(bb), f"{a!r} overlaps {b!r}"
    axes_box = fig.axes[0].get_window_extent()
    for gid, box in boxes.items():
        assert axes_box.contains(box.x0, box.y0) and axes_box.contains(box.x1, box.y1), gid
    # the side panel does not run into the legend, nor the legend into the map
    side = _texts(fig, "")
    legend = fig.legends[0].get_window_extent()
    assert not legend.overlaps(side["census"]) and not legend.overlaps(axes_box)
    assert not side["census"].overlaps(side["events"])
    for gid, box in side.items():
        assert fig.bbox.x0 <= box.x0 and box.x1 <= fig.bbox.x1, f"{gid!r} leaves the figure"
        assert fig.bbox.y0 <= box.y0 and box.y1 <= fig.bbox.y1, f"{gid!r} leaves the figure"


def test_a_non_square_arena_keeps_equal_aspect(tmp_path: Path) -> None:
    trace = pictures.read_trace(_write_trace(tmp_path, steps=2, width=20.0, height=5.0))
    fig = pictures.draw_arena(trace.header, next(iter(trace)))
    ax = fig.axes[0]
    box = ax.get_window_extent()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert box.width / (x1 - x0) == pytest.approx(box.height / (y1 - y0), rel=1e-3)


# -- the focus ---------------------------------------------------------------------------------
def test_focus_panels_count_what_the_snapshot_holds(tmp_path: Path) -> None:
    header = pictures.read_trace(_write_trace(tmp_path, steps=1)).header
    snap = pictures.read_focus(_write_focus(tmp_path))
    fig = pictures.draw_focus(header, snap, tmp_path / "focus.png")
    with Image.open(tmp_path / "focus.png") as im:
        assert im.format == "PNG" and im.size == (1200, 700)
    assert _text(fig, "panel:world_model").startswith("world model: 15 objects (11 placed, 4 ")
    assert _text(fig, "panel:focused_map").startswith("focused map: 7 objects (4 placed, 3 ")
    assert _text(fig, "everywhere:world_model").endswith("4\ncommunication 3, intention 1")
    assert _text(fig, "everywhere:focused_map").endswith("3\ncommunication 2, intention 1")
    points = {c.get_gid(): len(c.get_offsets()) for ax in fig.axes for c in ax.collections
              if (c.get_gid() or "").startswith("objects:")}
    assert points == {
        "objects:world_model:item:in": 2, "objects:world_model:item:out": 4,
        "objects:world_model:robot:in": 1, "objects:world_model:robot:out": 2,
        "objects:world_model:home:in": 1, "objects:world_model:puddle:out": 1,
        "objects:focused_map:item:in": 2, "objects:focused_map:robot:in": 1,
        "objects:focused_map:home:in": 1,
    }
    wm, fm = fig.axes[:2]
    assert wm.get_xlim() == fm.get_xlim() and wm.get_ylim() == fm.get_ylim()
    markers = {c.get_gid(): c.get_paths()[0].vertices.tobytes() for ax in fig.axes
               for c in ax.collections if (c.get_gid() or "").endswith(":in")}
    kinds = {"item", "robot", "home"}
    assert len({markers[f"objects:world_model:{k}:in"] for k in kinds}) == 3  # distinct markers
    boxes = _texts(fig, "")
    for (a, ba), (b, bb) in itertools.combinations(boxes.items(), 2):
        assert not ba.overlaps(bb), f"{a!r} overlaps {b!r}"


def test_an_empty_focus_is_drawn(tmp_path: Path) -> None:
    header = pictures.read_trace(_write_trace(tmp_path, steps=1)).header
    snap = pictures.FocusSnapshot("r9", 0.0, (1.0, 1.0, 0.0), (), ())
    fig = pictures.draw_focus(header, snap)
    assert _text(fig, "everywhere:focused_map") == "EveryWhere (no position): none"
    assert _text(fig, "panel:world_model").startswith("world model: 0 objects")


# -- animations and the whole directory ---------------------------------------------------------
def test_animate_writes_a_gif_with_one_frame_per_frame(tmp_path: Path) -> None:
    trace = pictures.read_trace(_write_trace(tmp_path, steps=40))
    frames = pictures.sample_frames(trace, 0.5)  # 0, 0.5, 1.0, 1.5, last (1.95)
    out = pictures.animate(trace.header, frames, tmp_path / "run.gif", fps=5)
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == 5 and im.size == (720, 576)


def test_mp4_without_ffmpeg_says_what_to_do(tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pictures, "_ffmpeg_available", lambda: False)
    trace = pictures.read_trace(_write_trace(tmp_path, steps=3))
    with pytest.raises(PictureError, match=r"needs ffmpeg.*\.gif.*install ffmpeg"):
        pictures.animate(trace.header, trace, tmp_path / "run.mp4")
    with pytest.raises(PictureError, match=r"\.gif or an \.mp4"):
        pictures.animate(trace.header, trace, tmp_path / "run.avi")
    with pytest.raises(PictureError, match="needs ffmpeg"):
        pictures.write_pictures(tmp_path, animation="mp4")
    assert not (tmp_path / "arena.png").exists()  # refused before drawing anything


def test_write_pictures_writes_every_picture(tmp_path: Path) -> None:
    _write_trace(tmp_path, steps=200)
    _write_focus(tmp_path)
    written = pictures.write_pictures(tmp_path, animation="gif", max_frames=6)
    assert written == [tmp_path / "arena.png", tmp_path / "focus.png", tmp_path / "arena.gif"]
    for path, kind in zip(written, ("PNG", "PNG", "GIF"), strict=True):
        with Image.open(path) as im:
            assert im.format == kind
    with Image.open(tmp_path / "arena.gif") as im:
        assert 2 <= im.n_frames <= 6
    last = (tmp_path / "arena.png").read_bytes()
    assert pictures.write_pictures(tmp_path) == written[:2]  # no animation unless asked
    assert (tmp_path / "arena.png").read_bytes() == last
    pictures.write_pictures(tmp_path, at=0.0)
    assert (tmp_path / "arena.png").read_bytes() != last


def test_write_pictures_needs_both_files(tmp_path: Path) -> None:
    _write_trace(tmp_path, steps=2)
    with pytest.raises(TraceFormatError, match=r"focus\.json: cannot read"):
        pictures.write_pictures(tmp_path)


def test_the_header_item_count_is_the_title_total(tmp_path: Path) -> None:
    _write_trace(tmp_path, steps=60, n_items=5)
    path = tmp_path / "trace.jsonl"
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    lines[0] = json.dumps({**json.loads(lines[0]), "items": 9}) + "\n"
    path.write_text("".join(lines), encoding="utf-8")
    trace = pictures.read_trace(path)
    assert trace.header.items == 9
    fig = pictures.draw_arena(trace.header, pictures.frame_at(trace, 100))
    assert _text(fig, "title:time").endswith("delivered 1 of 9")
    lines[0] = json.dumps({**json.loads(lines[0]), "items": "nine"}) + "\n"
    path.write_text("".join(lines), encoding="utf-8")
    with pytest.raises(TraceFormatError, match=r":1: header: items must be an integer"):
        pictures.read_trace(path)


def test_animation_frames_are_drawn_over_a_cached_background(tmp_path: Path) -> None:
    """A blitted frame looks like the same frame drawn in full; labels never overlap in any."""
    trace = pictures.read_trace(_write_trace(tmp_path, steps=60, n_robots=12, n_items=5))
    frames = list(trace)
    arena = pictures._Arena(trace.header, pictures._ANIMATION_DPI, animated=True)
    blitter = pictures._Blitter(arena)
    for frame in frames[::6]:
        blitter.draw(frame)
        visible = [t for t in arena.labels.values() if t[0].get_visible()]
        assert len(visible) == 12
        boxes = [t[0].get_window_extent(arena.renderer) for t in visible]
        for a, b in itertools.combinations(boxes, 2):
            assert not a.overlaps(b)
    blitted = np.asarray(arena.canvas.buffer_rgba()).astype(int)
    full = pictures._Arena(trace.header, pictures._ANIMATION_DPI)
    full.update(frames[::6][-1])
    full.canvas.draw()
    drawn = np.asarray(full.canvas.buffer_rgba()).astype(int)
    assert blitted.shape == drawn.shape == (576, 720, 4)
    assert np.abs(blitted - drawn).max() <= 2  # the same pixels, up to rounding
    assert len(blitter.sprites.kept) > 0  # texts seen before were pasted, not drawn


def test_an_animation_is_the_same_bytes_each_time(tmp_path: Path) -> None:
    trace = pictures.read_trace(_write_trace(tmp_path, steps=30))
    a = pictures.animate(trace.header, trace, tmp_path / "a.gif")
    b = pictures.animate(trace.header, trace, tmp_path / "b.gif")
    assert a.read_bytes() == b.read_bytes()
    with Image.open(a) as im:
        assert im.n_frames == 30


# -- the names of 0.1 ----------------------------------------------------------------------------
@pytest.mark.parametrize(("old", "new"), [("Frame", "TraceFrame"), ("RobotState", "RobotPose"),
                                          ("RobotSpec", "RobotInfo")])
def test_old_names_still_import_with_a_deprecation_warning(old: str, new: str) -> None:
    with pytest.warns(DeprecationWarning, match=rf"arena\.{old} is deprecated.*use .*\.{new}$"):
        cls = getattr(pictures, old)
    assert cls is getattr(pictures, new)
    with pytest.warns(DeprecationWarning, match=old):
        exec(f"from mapfocus.viz.arena import {old}", {})
    assert old not in pictures.__all__ and new in pictures.__all__


def test_new_names_and_unknown_names_do_not_warn() -> None:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert pictures.TraceFrame is not None
        with pytest.raises(AttributeError, match="no attribute 'Frames'"):
            getattr(pictures, "Frames")  # noqa: B009 -- a name the module does not have
