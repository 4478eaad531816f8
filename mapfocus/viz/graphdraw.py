"""Pictures of the graphs of :mod:`mapfocus.viz.graphs`: SVG and PNG, drawn with matplotlib.

:func:`render` writes a graph to a file chosen by its suffix: ``.svg`` and
``.png`` are pictures; ``.dot``, ``.graphml`` and ``.json`` are the data
writers of :mod:`mapfocus.viz.graphs`. :func:`figure` returns the picture as a
matplotlib :class:`~matplotlib.figure.Figure` to inspect or save yourself.

How a picture is made
    Every layout is computed here, deterministically, in *points* (1/72 in):
    each label is measured with the Agg renderer first, its box is sized to
    fit, and the boxes are placed so that they keep a gap. The figure is then
    made exactly as large as the drawing, with one axis unit per point, so
    the measured sizes are the drawn sizes and nothing is cut off.

    * ``behaviours`` -- three columns as in Fig. 2 of the paper: HLBs left, CBs
      in the middle, LLBs right. An edge from HLB to LLB crosses the middle
      column through a waypoint of its own (a "dummy" of the Sugiyama method),
      so it never runs behind a CB box. The order within each column comes
      from a few barycentre sweeps that keep the order with the fewest edge
      crossings; the positions are then the closest to each node's
      neighbours that keep the boxes apart (an isotonic regression).
    * ``fsa`` -- the same method on rows: the initial state on top, each state
      in the row of its distance from it (BFS); a transition spanning rows
      passes waypoints in between, parallel transitions leave and enter at
      separate ports, a self-transition is a loop on the right.
    * ``tree`` -- a tidy top-down tree, children left to right in order, with
      the symbols of py_trees: ``→`` sequence, ``?`` selector, ``⇉`` parallel,
      ``◇`` decorator.

    Edge labels (CB roles, transition conditions shortened to 40 characters)
    go to the first spot along their edge that overlaps no box and no other
    label. Texts carry a ``gid``: ``node:NAME:i`` for the i-th line of a
    node's box, ``edge:...`` for edge labels, ``legend:...``, ``header:...``
    and ``title``, which is what the tests check the layout with.

Only the Agg canvas is used (no ``pyplot``), so rendering never touches the
process's matplotlib backend and works without a display.
"""

from __future__ import annotations

import itertools
import math
import os
import textwrap
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache, lru_cache
from typing import Any, Literal, TypeAlias

import matplotlib
import networkx as nx
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch, Patch, Polygon
from matplotlib.path import Path
from matplotlib.text import Text

from mapfocus.errors import MapFocusError
from mapfocus.viz import graphs

__all__ = ["KINDS", "SUFFIXES", "Kind", "RenderError", "figure", "render"]

Kind: TypeAlias = Literal["behaviours", "fsa", "tree"]
KINDS: tuple[Kind, ...] = ("behaviours", "fsa", "tree")
#: The file suffixes :func:`render` writes.
SUFFIXES = (".svg", ".png", ".dot", ".graphml", ".json")
_MAX_PIXELS = 30000  # Agg's limit is 2**16 pixels a side; stay well under it

Pt: TypeAlias = tuple[float, float]
Seg: TypeAlias = tuple[Pt, Pt, Pt, Pt]  # one cubic Bézier segment
Rect: TypeAlias = tuple[float, float, float, float]  # x0, y0, x1, y1; y grows downward


class RenderError(MapFocusError, ValueError):
    """A graph cannot be rendered as asked (unknown suffix or kind)."""


# -- the entry points ---------------------------------------------------------------------
def render(graph: nx.Graph, out_path: str, *, kind: Kind, title: str | None = None) -> None:
    """Write ``graph`` to ``out_path``, in the format its suffix names.

    ``.svg`` and ``.png`` are pictures (see :func:`figure`); ``.dot``,
    ``.graphml`` and ``.json`` are written by :mod:`mapfocus.viz.graphs`.

    >>> render(nx.DiGraph(kind="tree"), "tree.pdf", kind="tree")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mapfocus.viz.graphdraw.RenderError: cannot write 'tree.pdf': unknown suffix '.pdf'; ...
    """
    suffix = os.path.splitext(out_path)[1].lower()
    if suffix not in SUFFIXES:
        raise RenderError(f"cannot write {out_path!r}: unknown suffix {suffix or '(none)'!r}; "
                          f"use one of {', '.join(SUFFIXES)}")
    _check_kind(graph, kind)
    if suffix in graphs.DATA_WRITERS:
        graphs.DATA_WRITERS[suffix](graph, out_path)
        return
    fig = figure(graph, kind=kind, title=title)
    # No dates, versions or random ids: the same graph gives the same bytes.
    metadata: dict[str, Any] = {"Date": None} if suffix == ".svg" else {"Software": None}
    with matplotlib.rc_context({"svg.hashsalt": "mapfocus"}):
        fig.savefig(out_path, format=suffix[1:], dpi=_dpi(fig), metadata=metadata)


def figure(graph: nx.Graph, *, kind: Kind, title: str | None = None) -> Figure:
    """The picture of ``graph`` (a graph of :mod:`mapfocus.viz.graphs` of ``kind``).

    ``title`` defaults to one naming the kind. The figure has an Agg canvas:
    ``fig.canvas.get_renderer()`` gives the renderer to measure texts with.
    """
    _check_kind(graph, kind)
    scenes: Mapping[str, Callable[[nx.Graph], _Scene]] = {
        "behaviours": _behaviour_scene, "fsa": _fsa_scene, "tree": _tree_scene}
    scene = scenes[kind](graph)
    return _draw(scene, title if title is not None else _default_title(graph, kind))


def _check_kind(graph: nx.Graph, kind: str) -> None:
    if kind not in KINDS:
        raise RenderError(f"unknown graph kind {kind!r}; use one of {', '.join(KINDS)}")
    declared = graph.graph.get("kind")
    if declared is not None and declared != kind:
        raise RenderError(f"the graph is a {declared!r} graph, not {kind!r}")


def _default_title(graph: nx.Graph, kind: str) -> str:
    if kind == "behaviours":
        return "Behaviours: HLBs, CBs and LLBs"
    if kind == "fsa" and "protocol" in graph.graph:
        return f"Protocol {graph.graph['protocol']}, role {graph.graph.get('role', '')}"
    if kind == "fsa":
        return "Selector automaton"
    root = graph.graph.get("root", "0")
    label = graph.nodes[root].get("label", "") if root in graph else ""
    return f"Behaviour tree {label}".strip()


def _dpi(fig: Figure) -> float:
    width, height = fig.get_size_inches()
    return min(150.0, _MAX_PIXELS / max(float(width), float(height), 1.0))


# -- text, boxes and scenes -----------------------------------------------------------------
@dataclass(frozen=True)
class _Font:
    size: float
    weight: str = "normal"
    color: str = "#222222"
    style: str = "normal"


_NAME = _Font(10, "bold")
_DETAIL = _Font(8, color="#555555", style="italic")
_RULE = _Font(9)
_EDGE = _Font(8)
_HEADER = _Font(11, "bold", "#333333")
_TITLE = _Font(13, "bold")
_LEGEND = _Font(8.5)
_LINE_GAP = 2.0


@cache
def _measure_figure() -> Figure:
    fig = Figure(dpi=72)
    FigureCanvasAgg(fig)
    return fig


@lru_cache(maxsize=8192)
def _text_size(text: str, font: _Font) -> Pt:
    """Width and height of ``text`` in points, as the Agg renderer lays it out."""
    fig = _measure_figure()
    artist = Text(0, 0, text, fontsize=font.size, fontweight=font.weight,
                  fontstyle=font.style, parse_math=False)
    artist.set_figure(fig)
    box = artist.get_window_extent(fig.canvas.get_renderer())  # type: ignore[attr-defined]
    return float(box.width), float(box.height)


@dataclass(frozen=True)
class _Shape:
    outline: Literal["box", "round", "stadium", "octagon", "parallelogram", "circle"]
    face: str
    edge: str
    width: float = 1.0
    double: bool = False
    padx: float = 8.0
    pady: float = 5.0


_Line: TypeAlias = tuple[str, _Font, Literal["center", "left"]]


@dataclass
class _Block:
    """A node's box: lines of text in an outline, centred at ``(x, y)``."""

    key: str
    lines: list[_Line]
    shape: _Shape
    divider: bool = False  # a rule under the first line (state boxes)
    min_w: float = 0.0
    min_h: float = 0.0
    gid: str | None = None
    x: float = 0.0
    y: float = 0.0
    w: float = field(init=False)
    h: float = field(init=False)

    def __post_init__(self) -> None:
        sizes = [_text_size(t, f) for t, f, _ in self.lines]
        extra = 4.0 if self.divider else 0.0
        self.w = max(self.min_w, max((w for w, _ in sizes), default=0) + 2 * self.shape.padx)
        text_h = sum(h for _, h in sizes) + _LINE_GAP * max(len(sizes) - 1, 0) + extra
        self.h = max(self.min_h, text_h + 2 * self.shape.pady)

    @property
    def rect(self) -> Rect:
        return (self.x - self.w / 2, self.y - self.h / 2, self.x + self.w / 2, self.y + self.h / 2)


@dataclass
class _Label:
    """A free text: edge label, column header, legend entry."""

    text: str
    font: _Font
    x: float
    y: float
    gid: str
    ha: Literal["center", "left"] = "center"
    boxed: bool = False

    @property
    def rect(self) -> Rect:
        w, h = _text_size(self.text, self.font)
        pad = 0.2 * self.font.size if self.boxed else 0.0
        x0 = self.x - w / 2 if self.ha == "center" else self.x
        return (x0 - pad, self.y - h / 2 - pad, x0 + w + pad, self.y + h / 2 + pad)


@dataclass
class _Edge:
    curve: list[Seg]
    color: str = "#555555"
    width: float = 1.0
    arrow: bool = True


@dataclass
class _Scene:
    blocks: list[_Block] = field(default_factory=list)
    edges: list[_Edge] = field(default_factory=list)
    labels: list[_Label] = field(default_factory=list)

    def obstacles(self) -> list[Rect]:
        return [_grow(b.rect, 2) for b in self.blocks] + [lab.rect for lab in self.labels]


# -- geometry ----------------------------------------------------------------------------------
def _grow(r: Rect, d: float) -> Rect:
    return (r[0] - d, r[1] - d, r[2] + d, r[3] + d)


def _overlap(a: Rect, b: Rect) -> float:
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return w * h if w > 0 and h > 0 else 0.0


def _union(rects: Iterable[Rect]) -> Rect:
    rs = list(rects)
    return (min(r[0] for r in rs), min(r[1] for r in rs), max(r[2] for r in rs),
            max(r[3] for r in rs))


def _line(p: Pt, q: Pt) -> Seg:
    return (p, (p[0] + (q[0] - p[0]) / 3, p[1] + (q[1] - p[1]) / 3),
            (p[0] + 2 * (q[0] - p[0]) / 3, p[1] + 2 * (q[1] - p[1]) / 3), q)


def _s_curve(p: Pt, q: Pt, *, horizontal: bool) -> Seg:
    """A cubic from ``p`` to ``q`` leaving and arriving along the flow axis."""
    if horizontal:
        dx = (q[0] - p[0]) / 2
        return (p, (p[0] + dx, p[1]), (q[0] - dx, q[1]), q)
    dy = (q[1] - p[1]) / 2
    return (p, (p[0], p[1] + dy), (q[0], q[1] - dy), q)


def _through(points: Sequence[Pt], *, horizontal: bool) -> list[Seg]:
    """S-curves between ``points[0], points[1]``, straight on to ``points[2]``, and so
    on alternately: the straight parts are the passes through waypoints."""
    return [_s_curve(p, q, horizontal=horizontal) if i % 2 == 0 else _line(p, q)
            for i, (p, q) in enumerate(itertools.pairwise(points))]


def _bezier(seg: Seg, t: float) -> Pt:
    u = 1 - t
    c = (u ** 3, 3 * u * u * t, 3 * u * t * t, t ** 3)
    return (sum(k * p[0] for k, p in zip(c, seg, strict=True)),
            sum(k * p[1] for k, p in zip(c, seg, strict=True)))


def _point(curve: Sequence[Seg], t: float) -> Pt:
    """The point at ``t`` (0..1) along a chain, each segment weighted by its chord."""
    lengths = [math.dist(s[0], s[3]) + 1e-9 for s in curve]
    target = t * sum(lengths)
    for seg, length in zip(curve, lengths, strict=True):
        if target <= length:
            return _bezier(seg, target / length)
        target -= length
    return curve[-1][3]


def _curve_rect(curve: Sequence[Seg]) -> Rect:
    pts = [_bezier(s, i / 16) for s in curve for i in range(17)]
    return (min(p[0] for p in pts), min(p[1] for p in pts), max(p[0] for p in pts),
            max(p[1] for p in pts))


def _spread(n: int, half: float, step: float = 12.0) -> list[float]:
    """``n`` port offsets, centred, ``step`` apart but within ``±half``."""
    if n <= 1:
        return [0.0] * n
    width = min(2 * max(half, 0.0), step * (n - 1))
    return [-width / 2 + i * width / (n - 1) for i in range(n)]


def _pack(desired: Sequence[float], seps: Sequence[float]) -> list[float]:
    """Positions closest to ``desired`` (least squares) with ``p[i+1] - p[i] >= seps[i]``.

    Subtracting the cumulative separations turns it into an isotonic
    regression, solved by pooling adjacent violators.

    >>> _pack([0, 0, 0], [10, 10])
    [-10.0, 0.0, 10.0]
    >>> _pack([0, 50], [10])
    [0.0, 50.0]
    """
    if not desired:
        return []
    offsets = [0.0]
    for s in seps:
        offsets.append(offsets[-1] + s)
    pools: list[list[float]] = []  # [sum, count]
    for d, o in zip(desired, offsets, strict=True):
        pools.append([d - o, 1.0])
        while len(pools) > 1 and pools[-2][0] / pools[-2][1] > pools[-1][0] / pools[-1][1]:
            s, c = pools.pop()
            pools[-1][0] += s
            pools[-1][1] += c
    flat = [s / c for s, c in pools for _ in range(int(c))]
    return [q + o for q, o in zip(flat, offsets, strict=True)]


# -- layered layout (Sugiyama-like): used for the behaviour columns and the FSA rows ----------
@dataclass
class _Layered:
    """Layers of slots (boxes, or waypoints of long edges) and links between
    slots of adjacent layers. ``size`` is a slot's extent along its layer."""

    layers: list[list[str]]
    size: dict[str, float]
    links: list[tuple[str, str]] = field(default_factory=list)
    dummies: set[str] = field(default_factory=set)
    gap: float = 14.0
    dummy_gap: float = 6.0

    def layer_of(self) -> dict[str, int]:
        return {s: i for i, layer in enumerate(self.layers) for s in layer}

    def neighbours(self) -> dict[str, list[str]]:
        out: dict[str, list[str]] = {s: [] for layer in self.layers for s in layer}
        for a, b in self.links:
            out[a].append(b)
            out[b].append(a)
        return out


def _crossings(lay: _Layered) -> int:
    """Edge crossings between adjacent layers for the current order."""
    rank = {s: i for layer in lay.layers for i, s in enumerate(layer)}
    where = lay.layer_of()
    segs: dict[int, list[Pt]] = {}
    for a, b in lay.links:
        lo, hi = (a, b) if where[a] < where[b] else (b, a)
        segs.setdefault(where[lo], []).append((rank[lo], rank[hi]))
    return sum(1 for ss in segs.values() for i, (a1, b1) in enumerate(ss)
               for a2, b2 in ss[i + 1:] if (a1 - a2) * (b1 - b2) < 0)


def _order(lay: _Layered, passes: int = 6) -> None:
    """Barycentre sweeps down and up; keeps the order with the fewest crossings."""
    best, best_crossings = [list(layer) for layer in lay.layers], _crossings(lay)
    nbrs, n = lay.neighbours(), len(lay.layers)
    for p in range(passes):
        down = p % 2 == 0
        for li in (range(1, n) if down else range(n - 2, -1, -1)):
            _sort_by_barycentre(lay, li, li - 1 if down else li + 1, nbrs)
        crossings = _crossings(lay)
        if crossings < best_crossings:
            best, best_crossings = [list(layer) for layer in lay.layers], crossings
    lay.layers = best


def _sort_by_barycentre(lay: _Layered, li: int, ref: int, nbrs: Mapping[str, list[str]]) -> None:
    rank = {s: i for i, s in enumerate(lay.layers[ref])}
    layer = lay.layers[li]

    def barycentre(i: int) -> float:
        ranks = [rank[o] * len(layer) / max(len(rank), 1) for o in nbrs[layer[i]] if o in rank]
        return sum(ranks) / len(ranks) if ranks else float(i)

    order = sorted(range(len(layer)), key=barycentre)
    lay.layers[li] = [layer[i] for i in order]


def _positions(lay: _Layered, rounds: int = 4) -> dict[str, float]:
    """Slot centres along their layer: near their neighbours, never overlapping."""
    pos: dict[str, float] = {}
    for layer in lay.layers:
        pos.update(zip(layer, _pack([0.0] * len(layer), _seps(lay, layer)), strict=True))
    nbrs, n = lay.neighbours(), len(lay.layers)
    for _ in range(rounds):
        for li in [*range(n), *range(n - 1, -1, -1)]:
            layer = lay.layers[li]
            desired = [_mean([pos[o] for o in nbrs[s]], pos[s]) for s in layer]
            pos.update(zip(layer, _pack(desired, _seps(lay, layer)), strict=True))
    return pos


def _seps(lay: _Layered, layer: Sequence[str]) -> list[float]:
    def gap(a: str, b: str) -> float:
        return lay.dummy_gap if a in lay.dummies or b in lay.dummies else lay.gap

    return [(lay.size[a] + lay.size[b]) / 2 + gap(a, b)
            for a, b in itertools.pairwise(layer)]


def _mean(values: Sequence[float], default: float) -> float:
    return sum(values) / len(values) if values else default


def _ports(ends: Iterable[tuple[str, str, int, float]], half: Callable[[str], float]
           ) -> dict[tuple[str, str, int], float]:
    """Offsets of edge ends along the side of their box, so that ends sharing a
    side are spread in the order of where the edges go (``other``), ties by
    edge index. ``ends`` holds ``(node, side, edge index, other)``."""
    by_side: dict[tuple[str, str], list[tuple[float, int]]] = {}
    for node, side, index, other in ends:
        by_side.setdefault((node, side), []).append((other, index))
    out: dict[tuple[str, str, int], float] = {}
    for (node, side), items in by_side.items():
        items.sort()
        for (_, index), off in zip(items, _spread(len(items), half(node)), strict=True):
            out[(node, side, index)] = off
    return out


# -- label placement -----------------------------------------------------------------------------
_TRIES = (0.5, 0.4, 0.6, 0.3, 0.7, 0.22, 0.78, 0.15, 0.85)


@dataclass
class _Pending:
    """An edge label still to place, on ``curve``."""

    curve: list[Seg]
    text: str
    font: _Font
    gid: str
    prefer: int = 0


def _place_labels(scene: _Scene, pending: Iterable[_Pending]) -> None:
    """Place edge labels once every edge is known, so that they can avoid them all."""
    for p in pending:
        _place_label(scene, p)


def _place_label(scene: _Scene, p: _Pending) -> _Label:
    """Put a label on its curve where it overlaps no box and no placed label, and
    crosses as few other edges as it can.

    Spots are tried from the middle of the curve outward; at each, on the
    curve first, then beside it -- or, with ``prefer`` -1 or 1, beside it on
    the left or the right first (for edges that run side by side). The first
    spot that touches nothing wins; else the one touching least.
    """
    w, h = _text_size(p.text, p.font)
    beside = [(w / 2 + 5, 0.0), (-w / 2 - 5, 0.0)]
    offsets = [(0.0, 0.0), *(beside[::-1] if p.prefer < 0 else beside),
               (0.0, -h / 2 - 4), (0.0, h / 2 + 4)]
    if p.prefer:
        offsets.insert(0, offsets.pop(1))
    obstacles = scene.obstacles()
    others = [pt for e in scene.edges if e.curve is not p.curve
              for seg in e.curve for pt in (_bezier(seg, i / 12) for i in range(13))]
    best, best_cost = None, math.inf
    for t in _TRIES:
        px, py = _point(p.curve, t)
        for dx, dy in offsets:
            label = _Label(p.text, p.font, px + dx, py + dy, p.gid, boxed=True)
            cost = 1000 * sum(_overlap(label.rect, o) for o in obstacles) + sum(
                1 for pt in others if _inside(pt, label.rect))
            if cost < best_cost:
                best, best_cost = label, cost
            if cost == 0:
                scene.labels.append(label)
                return label
    assert best is not None
    scene.labels.append(best)
    return best


def _inside(p: Pt, r: Rect) -> bool:
    return r[0] <= p[0] <= r[2] and r[1] <= p[1] <= r[3]


# -- drawing a scene ---------------------------------------------------------------------------
_PAD = 12.0


def _draw(scene: _Scene, title: str | None) -> Figure:
    if title:
        _add_title(scene, title)
    x0, y0, x1, y1 = _grow(_scene_rect(scene), _PAD)
    fig = Figure(figsize=((x1 - x0) / 72, (y1 - y0) / 72), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y1, y0)  # y grows downward, as in the layouts
    ax.set_axis_off()
    for edge in scene.edges:
        _draw_edge(ax, edge)
    for block in scene.blocks:
        _draw_block(ax, block)
    for label in scene.labels:
        _draw_label(ax, label)
    return fig


def _scene_rect(scene: _Scene) -> Rect:
    rects = [b.rect for b in scene.blocks] + [lab.rect for lab in scene.labels]
    rects += [_grow(_curve_rect(e.curve), 4) for e in scene.edges]
    return _union(rects) if rects else (0.0, 0.0, 100.0, 40.0)


def _add_title(scene: _Scene, title: str) -> None:
    x0, y0, x1, _ = _scene_rect(scene)
    _, h = _text_size(title, _TITLE)
    scene.labels.append(_Label(title, _TITLE, (x0 + x1) / 2, y0 - 12 - h / 2, "title"))


def _draw_edge(ax: Axes, edge: _Edge) -> None:
    verts: list[Pt] = [edge.curve[0][0]]
    for seg in edge.curve:
        verts.extend(seg[1:])
    codes = [Path.MOVETO] + [Path.CURVE4] * (len(verts) - 1)
    style = "-|>,head_length=6,head_width=3" if edge.arrow else "-"
    ax.add_patch(FancyArrowPatch(path=Path(verts, codes), arrowstyle=style, color=edge.color,
                                 linewidth=edge.width, shrinkA=0, shrinkB=0, zorder=1))


def _draw_block(ax: Axes, b: _Block) -> None:
    for patch in _outlines(b):
        ax.add_patch(patch)
    y = b.y - b.h / 2 + b.shape.pady
    for i, (text, font, align) in enumerate(b.lines):
        _, h = _text_size(text, font)
        x = b.x if align == "center" else b.x - b.w / 2 + b.shape.padx
        ax.text(x, y + h / 2, text, fontsize=font.size, fontweight=font.weight,
                fontstyle=font.style, color=font.color, ha=align, va="center",
                gid=f"{b.gid or 'node:' + b.key}:{i}", parse_math=False, zorder=4)
        y += h + _LINE_GAP
        if i == 0 and b.divider:
            ax.plot([b.x - b.w / 2, b.x + b.w / 2], [y + 1, y + 1], color=b.shape.edge,
                    linewidth=0.8, zorder=3)
            y += 4


def _outlines(b: _Block) -> list[Patch]:
    s = b.shape
    out = [_outline(s, b.x, b.y, b.w, b.h)]
    if s.double:
        out.append(_outline(s, b.x, b.y, b.w - 6, b.h - 6, fill=False))
    return out


def _outline(s: _Shape, x: float, y: float, w: float, h: float, *, fill: bool = True) -> Patch:
    face = s.face if fill else "none"
    if s.outline in ("octagon", "parallelogram"):
        return Polygon(_polygon(s.outline, x, y, w, h), closed=True, edgecolor=s.edge,
                       facecolor=face, linewidth=s.width, zorder=2)
    boxstyle = {"box": "square,pad=0", "round": "round,pad=0,rounding_size=6",
                "stadium": f"round,pad=0,rounding_size={h / 2:.2f}",
                "circle": f"round,pad=0,rounding_size={min(w, h) / 2:.2f}"}[s.outline]
    return FancyBboxPatch((x - w / 2, y - h / 2), w, h, boxstyle=boxstyle, edgecolor=s.edge,
                          facecolor=face, linewidth=s.width, zorder=2)


def _polygon(outline: str, x: float, y: float, w: float, h: float) -> list[Pt]:
    x0, x1, y0, y1 = x - w / 2, x + w / 2, y - h / 2, y + h / 2
    if outline == "parallelogram":
        k = min(8.0, w / 6)
        return [(x0 + k, y0), (x1, y0), (x1 - k, y1), (x0, y1)]
    c = min(6.0, h / 3)
    return [(x0 + c, y0), (x1 - c, y0), (x1, y0 + c), (x1, y1 - c), (x1 - c, y1), (x0 + c, y1),
            (x0, y1 - c), (x0, y0 + c)]


def _draw_label(ax: Axes, lab: _Label) -> None:
    bbox = {"boxstyle": "round,pad=0.2", "facecolor": "white", "edgecolor": "none",
            "alpha": 0.92} if lab.boxed else None
    ax.text(lab.x, lab.y, lab.text, fontsize=lab.font.size, fontweight=lab.font.weight,
            fontstyle=lab.font.style, color=lab.font.color, ha=lab.ha, va="center", gid=lab.gid,
            bbox=bbox, parse_math=False, zorder=5)


def _legend(scene: _Scene, entries: Sequence[tuple[_Shape | str, str]], y: float,
            centre: float) -> None:
    """A row of legend entries: a swatch (a box shape, or a colour for an
    arrow) and its text, centred on ``centre``."""
    widths = [34 + _text_size(text, _LEGEND)[0] for _, text in entries]
    x = centre - (sum(widths) + 16 * (len(entries) - 1)) / 2
    for (swatch, text), width in zip(entries, widths, strict=True):
        if isinstance(swatch, _Shape):
            scene.blocks.append(_Block(f"legend-{text}", [], swatch, min_w=22, min_h=13,
                                       gid=f"legend-swatch:{text}", x=x + 11, y=y))
        else:
            scene.edges.append(_Edge([_line((x, y), (x + 24, y))], color=swatch, width=1.3))
        scene.labels.append(_Label(text, _LEGEND, x + 30, y, f"legend:{text}", ha="left"))
        x += width + 16


# -- behaviours: three columns as in Fig. 2 ------------------------------------------------------
_COLUMN = {"hlb": 0, "cb": 1, "llb": 2}
_LAYER_SHAPE = {
    "hlb": _Shape("round", "#dbe9f6", "#3c6ea8", 1.2),
    "cb": _Shape("round", "#fde3c4", "#c8741f", 1.4, double=True, padx=11, pady=8),
    "llb": _Shape("box", "#e6efdc", "#5b8a3c", 1.0),
}
_LAYER_NAME = {"hlb": "HLB (high level)", "cb": "CB (cooperative)", "llb": "LLB (low level)"}
_ROLE_COLOURS = ("#b03a2e", "#1f618d", "#7d3c98", "#117a65", "#9a7d0a")
_COLUMN_GAP = 120.0


def _behaviour_block(name: str, attrs: Mapping[str, Any]) -> _Block:
    layer = str(attrs.get("layer", "llb"))
    lines: list[_Line] = [(str(attrs.get("label", name)), _NAME, "center")]
    if layer == "llb" and attrs.get("action"):
        lines.append((str(attrs["action"]), _DETAIL, "center"))
    elif attrs.get("doc"):
        lines += [(text, _DETAIL, "center") for text in _wrap(str(attrs["doc"]), 30, 2)]
    if attrs.get("roles"):
        lines.append(("roles: " + ", ".join(map(str, attrs["roles"])), _DETAIL, "center"))
    return _Block(name, lines, _LAYER_SHAPE.get(layer, _LAYER_SHAPE["llb"]), min_w=70)


def _wrap(text: str, width: int, max_lines: int) -> list[str]:
    lines = textwrap.wrap(" ".join(text.split()), width) or [""]
    if len(lines) > max_lines:
        lines = [*lines[: max_lines - 1], graphs.shorten(" ".join(lines[max_lines - 1:]), width)]
    return lines


def _column(attrs: Mapping[str, Any]) -> int:
    return _COLUMN.get(str(attrs.get("layer")), 2)


def _behaviour_layers(g: nx.DiGraph, blocks: Mapping[str, _Block]) -> _Layered:
    lay = _Layered([[], [], []], {n: b.h for n, b in blocks.items()}, gap=12.0)
    for n, attrs in g.nodes(data=True):
        lay.layers[_column(attrs)].append(n)
    for u, v in g.edges():
        cu, cv = _column(g.nodes[u]), _column(g.nodes[v])
        if abs(cu - cv) == 1:
            lay.links.append((u, v))
        elif abs(cu - cv) == 2:
            dummy = _dummy(u, v)
            lay.layers[1].append(dummy)
            lay.size[dummy] = 1.0
            lay.dummies.add(dummy)
            lay.links += [(u, dummy), (dummy, v)]
    return lay


def _dummy(u: str, v: str, k: object = "") -> str:
    return f"~{u}~{v}~{k}"


def _behaviour_scene(g: nx.DiGraph) -> _Scene:
    blocks = {n: _behaviour_block(n, a) for n, a in g.nodes(data=True)}
    lay = _behaviour_layers(g, blocks)
    _order(lay)
    ys = _positions(lay)
    xs = _column_centres(lay, blocks)
    for n, b in blocks.items():
        b.x, b.y = xs[_column(g.nodes[n])], ys[n]
    scene = _Scene(blocks=list(blocks.values()))
    middle = max((blocks[s].w for s in lay.layers[1] if s in blocks), default=0.0)
    _behaviour_edges(scene, g, blocks, ys, xs[1], middle)
    _column_headers(scene, g, xs)
    _behaviour_legend(scene, g)
    return scene


def _column_centres(lay: _Layered, blocks: Mapping[str, _Block]) -> list[float]:
    widths = [max((blocks[s].w for s in layer if s in blocks), default=0.0)
              for layer in lay.layers]
    return [widths[0] / 2, widths[0] + _COLUMN_GAP + widths[1] / 2,
            widths[0] + 2 * _COLUMN_GAP + widths[1] + widths[2] / 2]


def _behaviour_edges(scene: _Scene, g: nx.DiGraph, blocks: Mapping[str, _Block],
                     ys: Mapping[str, float], mid_x: float, mid_w: float) -> None:
    edges = list(g.edges(data=True))
    ends: list[tuple[str, str, int, float]] = []
    for i, (u, v, _) in enumerate(edges):
        first = ys.get(_dummy(u, v), ys[v])
        last = ys.get(_dummy(u, v), ys[u])
        su, sv = _sides(_column(g.nodes[u]), _column(g.nodes[v]))
        ends += [(u, su, i, first), (v, sv, i, last)]
    ports = _ports(ends, lambda n: blocks[n].h / 2 - 4)
    roles = _role_colours(g)
    pending = []
    for i, (u, v, attrs) in enumerate(edges):
        curve = _behaviour_curve(g, blocks, ports, i, (u, v), ys, (mid_x, mid_w))
        colour = roles.get(str(attrs.get("role", "")).split(", ")[0], "#5d6d7e")
        scene.edges.append(_Edge(curve, colour, 1.3 if attrs.get("role") else 1.0))
        if attrs.get("role"):
            pending.append(_Pending(curve, str(attrs["role"]), _Font(8, color=colour),
                                    f"edge:{u}->{v}"))
    _place_labels(scene, pending)


def _sides(cu: int, cv: int) -> tuple[str, str]:
    if cu == cv:
        return ("right", "right") if cu == 2 else ("left", "left")
    return ("right", "left") if cu < cv else ("left", "right")


def _behaviour_curve(g: nx.DiGraph, blocks: Mapping[str, _Block],
                     ports: Mapping[tuple[str, str, int], float], i: int, uv: tuple[str, str],
                     ys: Mapping[str, float], middle: tuple[float, float]) -> list[Seg]:
    u, v = uv
    cu, cv = _column(g.nodes[u]), _column(g.nodes[v])
    su, sv = _sides(cu, cv)
    bu, bv = blocks[u], blocks[v]
    p = (bu.x + (bu.w / 2 if su == "right" else -bu.w / 2), bu.y + ports[(u, su, i)])
    q = (bv.x + (bv.w / 2 if sv == "right" else -bv.w / 2), bv.y + ports[(v, sv, i)])
    if cu == cv:
        bulge = (30 + 0.25 * abs(q[1] - p[1])) * (1 if su == "right" else -1)
        return [(p, (p[0] + bulge, p[1]), (q[0] + bulge, q[1]), q)]
    if abs(cu - cv) == 1:
        return _through([p, q], horizontal=True)
    yd, (mx, mw) = ys[_dummy(u, v)], middle
    a, b = (mx - mw / 2, yd), (mx + mw / 2, yd)
    return _through([p, a, b, q] if cu < cv else [p, b, a, q], horizontal=True)


def _role_colours(g: nx.DiGraph) -> dict[str, str]:
    roles: list[str] = []
    for _, _, role in g.edges(data="role"):
        for r in str(role or "").split(", "):
            if r and r not in roles:
                roles.append(r)
    return {r: _ROLE_COLOURS[i % len(_ROLE_COLOURS)] for i, r in enumerate(roles)}


def _column_headers(scene: _Scene, g: nx.DiGraph, xs: Sequence[float]) -> None:
    if not scene.blocks:
        return
    top = _union(b.rect for b in scene.blocks)[1]
    used = {_column(a) for _, a in g.nodes(data=True)}
    for layer, col in _COLUMN.items():
        if col in used:
            scene.labels.append(_Label(f"{layer.upper()}s", _HEADER, xs[col], top - 20,
                                       f"header:{layer}"))


def _behaviour_legend(scene: _Scene, g: nx.DiGraph) -> None:
    if not scene.blocks:
        return
    x0, _, x1, y1 = _scene_rect(scene)
    used = {str(a.get("layer")) for _, a in g.nodes(data=True)}
    entries: list[tuple[_Shape | str, str]] = [
        (_LAYER_SHAPE[layer], _LAYER_NAME[layer]) for layer in ("hlb", "cb", "llb")
        if layer in used]
    entries.append(("#5d6d7e", "uses"))
    entries += [(colour, f"role {role}") for role, colour in _role_colours(g).items()]
    _legend(scene, entries, y1 + 22, (x0 + x1) / 2)


# -- the Selector's automaton ----------------------------------------------------------------
_STATE = _Shape("round", "#f4f6f7", "#34495e", 1.2, padx=9, pady=6)
_INITIAL = _Shape("round", "#eaf2f8", "#1f618d", 1.8, padx=9, pady=6)
_START = _Shape("circle", "#1f618d", "#1f618d", padx=0, pady=0)
_LOOP = 42.0


def _state_block(name: str, attrs: Mapping[str, Any]) -> _Block:
    lines: list[_Line] = [(str(attrs.get("label", name)), _NAME, "center")]
    guards = list(attrs.get("guards", []))
    for i, run in enumerate(attrs.get("behaviours", []), 1):
        guard = guards[i - 1] if i - 1 < len(guards) else ""
        lines.append((f"{i}. {run}", _RULE, "left"))
        if guard:
            lines.append((f"     if {graphs.shorten(str(guard), 34)}", _DETAIL, "left"))
    shape = _INITIAL if attrs.get("initial") else _STATE
    if attrs.get("final"):
        shape = _Shape(shape.outline, shape.face, shape.edge, shape.width, True, 11, 8)
    return _Block(name, lines, shape, divider=len(lines) > 1, min_w=80)


def _bfs_rows(g: nx.MultiDiGraph) -> dict[str, int]:
    """Each state's distance from the initial one; unreachable ones below the rest."""
    row: dict[str, int] = {}
    starts = [g.graph["initial"]] if g.graph.get("initial") in g else []
    for start in [*starts, *g.nodes]:
        if start in row:
            continue
        row[start] = max(row.values(), default=-1) + 1
        queue = deque([start])
        while queue:
            s = queue.popleft()
            for t in g.successors(s):
                if t not in row:
                    row[t] = row[s] + 1
                    queue.append(t)
    return row


def _fsa_layers(g: nx.MultiDiGraph, blocks: Mapping[str, _Block], row: Mapping[str, int]
                ) -> tuple[_Layered, dict[tuple[str, str, Any], list[str]]]:
    """Rows of states, with a waypoint per row crossed by a transition."""
    n_rows = max(row.values(), default=-1) + 1
    lay = _Layered([[] for _ in range(n_rows)], {}, gap=56.0, dummy_gap=14.0)
    for s in g.nodes:
        lay.layers[row[s]].append(s)
        loops = g.number_of_edges(s, s)
        lay.size[s] = blocks[s].w + (2 * (_LOOP + 12) if loops else 0)
    chains: dict[tuple[str, str, Any], list[str]] = {}
    for u, v, k in g.edges(keys=True):
        if row[u] == row[v]:
            continue
        step = 1 if row[v] > row[u] else -1
        chain = [u, *(_dummy(u, v, f"{k}~{r}") for r in range(row[u] + step, row[v], step)), v]
        for r, d in zip(range(row[u] + step, row[v], step), chain[1:-1], strict=True):
            lay.layers[r].append(d)
            lay.size[d] = 4.0
            lay.dummies.add(d)
        lay.links += list(itertools.pairwise(chain))
        chains[(u, v, k)] = chain
    return lay, chains


def _fsa_scene(g: nx.MultiDiGraph) -> _Scene:
    blocks = {s: _state_block(s, a) for s, a in g.nodes(data=True)}
    row = _bfs_rows(g)
    lay, chains = _fsa_layers(g, blocks, row)
    _order(lay)
    xs = _positions(lay)
    bands = _row_bands(g, lay, blocks, chains)
    for s, b in blocks.items():
        top, bottom = bands[row[s]]
        b.x, b.y = xs[s], (top + bottom) / 2
    scene = _Scene(blocks=list(blocks.values()))
    _start_marker(scene, g, blocks)
    _fsa_edges(scene, g, blocks, chains, xs, (row, bands))
    return scene


def _row_bands(g: nx.MultiDiGraph, lay: _Layered, blocks: Mapping[str, _Block],
               chains: Mapping[tuple[str, str, Any], list[str]]) -> list[tuple[float, float]]:
    """Top and bottom of each row; the gap below a row grows with the labels crossing it."""
    where = lay.layer_of()
    crossing = [0] * len(lay.layers)
    for chain in chains.values():
        for a, b in itertools.pairwise(chain):
            crossing[min(where[a], where[b])] += 1
    bands, top = [], 0.0
    for i, layer in enumerate(lay.layers):
        height = max((blocks[s].h for s in layer if s in blocks), default=10.0)
        bands.append((top, top + height))
        top += height + max(60.0, 36.0 + 17.0 * crossing[i])
    return bands


def _start_marker(scene: _Scene, g: nx.MultiDiGraph, blocks: Mapping[str, _Block]) -> None:
    initial = g.graph.get("initial")
    if initial not in blocks:
        return
    b = blocks[initial]
    dot = _Block("start", [], _START, min_w=10, min_h=10, gid="start", x=b.x - b.w / 2 - 34,
                 y=b.y)
    scene.blocks.append(dot)
    scene.edges.append(_Edge([_line((dot.x + 5, dot.y), (b.x - b.w / 2, b.y))], "#1f618d",
                             1.4))


def _fsa_edges(scene: _Scene, g: nx.MultiDiGraph, blocks: Mapping[str, _Block],
               chains: Mapping[tuple[str, str, Any], list[str]], xs: Mapping[str, float],
               rows: tuple[Mapping[str, int], list[tuple[float, float]]]) -> None:
    edges = list(g.edges(keys=True, data=True))
    texts = [graphs.shorten(str(attrs.get("label", ""))) for *_, attrs in edges]
    mids = _bulges(edges, chains, blocks)
    ports = _ports(_fsa_ends(edges, chains, xs, rows[0], mids), lambda s: blocks[s].w / 2 - 10)
    loops: dict[str, int] = {}
    pending = []
    for i, (u, v, k, _) in enumerate(edges):
        if u == v:
            loops[u] = loops.get(u, 0) + 1
            curve = _loop(blocks[u], loops[u])
        elif (u, v, k) in chains:
            curve = _chain_curve(blocks, chains[(u, v, k)], ports, i, xs, rows, mids.get(i))
        else:
            curve = _same_row_curve(blocks[u], blocks[v], ports, i)
        scene.edges.append(_Edge(curve, "#34495e", 1.1))
        if texts[i]:
            pending.append(_Pending(curve, texts[i], _EDGE, f"edge:{u}->{v}:{k}",
                                    _label_side(blocks[u], blocks[v], mids.get(i))))
    _place_labels(scene, pending)


def _label_side(bu: _Block, bv: _Block, mid: Pt | None) -> int:
    """Where an edge's label goes first: beside a loop or a pulled-apart edge,
    on its outer side (-1 left, 1 right); else on the edge (0)."""
    if bu is bv:
        return 1
    if mid is None or abs(mid[0] - (bu.x + bv.x) / 2) < 1:
        return 0
    return 1 if mid[0] > (bu.x + bv.x) / 2 else -1


def _bulges(edges: Sequence[tuple[str, str, Any, Any]],
            chains: Mapping[tuple[str, str, Any], list[str]], blocks: Mapping[str, _Block]
            ) -> dict[int, Pt]:
    """Midpoints that pull apart transitions between the same two states in
    adjacent rows (either way), so that each can carry its label beside it."""
    groups: dict[frozenset[str], list[int]] = {}
    for i, (u, v, k, _) in enumerate(edges):
        if len(chains.get((u, v, k), ())) == 2:
            groups.setdefault(frozenset((u, v)), []).append(i)
    mids: dict[int, Pt] = {}
    for members in groups.values():
        if len(members) < 2:
            continue
        u, v = edges[members[0]][0], edges[members[0]][1]
        bu, bv = blocks[u], blocks[v]
        upper, lower = (bu, bv) if bu.y < bv.y else (bv, bu)
        cx, cy = (bu.x + bv.x) / 2, (upper.rect[3] + lower.rect[1]) / 2
        step = 34.0
        for j, i in enumerate(members):
            mids[i] = (cx + (j - (len(members) - 1) / 2) * step, cy)
    return mids


def _fsa_ends(edges: Sequence[tuple[str, str, Any, Any]],
              chains: Mapping[tuple[str, str, Any], list[str]], xs: Mapping[str, float],
              row: Mapping[str, int], mids: Mapping[int, Pt]) -> list[tuple[str, str, int, float]]:
    ends: list[tuple[str, str, int, float]] = []
    for i, (u, v, k, _) in enumerate(edges):
        chain = chains.get((u, v, k))
        if chain is not None:
            down = row[v] > row[u]
            after, before = (mids[i][0],) * 2 if i in mids else (xs[chain[1]], xs[chain[-2]])
            ends.append((u, "bottom" if down else "top", i, after))
            ends.append((v, "top" if down else "bottom", i, before))
        elif u != v:
            side = _same_row_side(xs[u], xs[v])
            ends += [(u, side, i, xs[v]), (v, side, i, xs[u])]
    return ends


def _chain_curve(blocks: Mapping[str, _Block], chain: Sequence[str],
                 ports: Mapping[tuple[str, str, int], float], i: int, xs: Mapping[str, float],
                 rows: tuple[Mapping[str, int], list[tuple[float, float]]],
                 mid: Pt | None = None) -> list[Seg]:
    row, bands = rows
    u, v = chain[0], chain[-1]
    down = row[v] > row[u]
    bu, bv = blocks[u], blocks[v]
    su, sv = ("bottom", "top") if down else ("top", "bottom")
    points: list[Pt] = [(bu.x + ports[(u, su, i)], bu.rect[3] if down else bu.rect[1])]
    for step, d in enumerate(chain[1:-1], 1):
        top, bottom = bands[row[u] + (step if down else -step)]
        points += [(xs[d], top), (xs[d], bottom)] if down else [(xs[d], bottom), (xs[d], top)]
    points.append((bv.x + ports[(v, sv, i)], bv.rect[1] if down else bv.rect[3]))
    if mid is not None and len(points) == 2:
        return [_bow(points[0], points[1], mid)]
    return _through(points, horizontal=False)


def _bow(p: Pt, q: Pt, mid: Pt) -> Seg:
    """A cubic from ``p`` to ``q`` (vertical flow) whose middle passes ``mid``."""
    off = 4 / 3 * (mid[0] - (p[0] + q[0]) / 2)
    dy = (q[1] - p[1]) / 2
    return (p, (p[0] + off, p[1] + dy), (q[0] + off, q[1] - dy), q)


def _same_row_side(xu: float, xv: float) -> str:
    """Transitions within a row arc over it going right, under it going left."""
    return "top" if xu < xv else "bottom"


def _same_row_curve(bu: _Block, bv: _Block, ports: Mapping[tuple[str, str, int], float],
                    i: int) -> list[Seg]:
    side = _same_row_side(bu.x, bv.x)
    edge = 1 if side == "top" else 3
    p = (bu.x + ports[(bu.key, side, i)], bu.rect[edge])
    q = (bv.x + ports[(bv.key, side, i)], bv.rect[edge])
    lift = (34 + 0.12 * abs(q[0] - p[0])) * (1 if side == "top" else -1)
    return [(p, (p[0], p[1] - lift), (q[0], q[1] - lift), q)]


def _loop(b: _Block, n: int) -> list[Seg]:
    x, reach = b.rect[2], _LOOP * (0.8 + 0.4 * n)
    p, q = (x, b.y - b.h / 4), (x, b.y + b.h / 4)
    return [(p, (x + reach, p[1] - 14 * n), (x + reach, q[1] + 14 * n), q)]


# -- behaviour trees ------------------------------------------------------------------------
_TREE_SHAPE = {
    "sequence": _Shape("box", "#fdebd0", "#ca6f1e", 1.3),
    "selector": _Shape("octagon", "#d6f5f5", "#17a2a2", 1.3, padx=12),
    "parallel": _Shape("parallelogram", "#fcf3cf", "#b7950b", 1.3, padx=16),
    "decorator": _Shape("stadium", "#f8f9f9", "#7f8c8d", 1.1, padx=12),
    "action": _Shape("round", "#eaecee", "#566573", 1.0),
    "condition": _Shape("stadium", "#fef9e7", "#b9770e", 1.0, padx=12),
}
_DECORATOR_SYMBOL = "◇"
_DECORATOR_PARAM = {"retry": "×{:g} attempts", "repeat": "×{:g}", "timeout": "{:g} s"}
_SIBLING_GAP, _DEPTH_GAP = 14.0, 38.0


def _tree_block(node: str, attrs: Mapping[str, Any]) -> _Block:
    kind, category = str(attrs.get("kind", "")), str(attrs.get("category", ""))
    label = str(attrs.get("label", node))
    symbol = graphs.COMPOSITE_SYMBOLS.get(kind, _DECORATOR_SYMBOL if category == "decorator"
                                          else "")
    lines: list[_Line] = [(f"{symbol} {label}".strip(), _Font(9.5, "bold"), "center")]
    detail = _tree_detail(kind, category, label, attrs)
    if detail:
        lines.append((detail, _DETAIL, "center"))
    shape = _TREE_SHAPE.get(kind, _TREE_SHAPE.get(category, _TREE_SHAPE["action"]))
    return _Block(node, lines, shape, min_w=40)


def _tree_detail(kind: str, category: str, label: str, attrs: Mapping[str, Any]) -> str:
    if kind in ("sequence", "selector"):
        return "memory" if attrs.get("memory") else ""
    if kind == "parallel":
        policy = str(attrs.get("policy", "")).replace("_", " ")
        return policy + (", synchronised" if attrs.get("synchronise") else "")
    if category == "decorator":
        param = attrs.get("param")
        shown = kind.replace("_", " ") if kind != label else ""
        if isinstance(param, int | float):
            shown += " " + _DECORATOR_PARAM.get(kind, "{:g}").format(param)
        return shown.strip()
    if category == "action":
        params = attrs.get("params") or {}
        args = ", ".join(f"{k}={v}" for k, v in params.items())
        return graphs.shorten(f"{attrs.get('key', '')}({args})", 36)
    key = str(attrs.get("key", ""))
    return graphs.shorten(key, 36) if key and key != label else ""


def _tree_scene(g: nx.DiGraph) -> _Scene:
    root = g.graph.get("root")
    if root not in g:
        roots = [n for n in g.nodes if g.in_degree(n) == 0]
        root = roots[0] if roots else None
    scene = _Scene()
    if root is None:
        return scene
    blocks = {n: _tree_block(n, a) for n, a in g.nodes(data=True)}
    children = {n: [v for _, v, _ in sorted(g.out_edges(n, data="order"),
                                            key=lambda e: (e[2] is None, e[2]))] for n in g}
    widths: dict[str, float] = {}
    _subtree_width(root, children, blocks, widths)
    depth_y = _depth_rows(root, children, blocks)
    _place_tree(root, 0.0, 0, children, blocks, widths, depth_y)
    scene.blocks = [blocks[n] for n in nx.dfs_preorder_nodes(g, root)]
    for n in scene.blocks:
        for c in children[n.key]:
            bc = blocks[c]
            scene.edges.append(_Edge(_through([(n.x, n.rect[3]), (bc.x, bc.rect[1])],
                                              horizontal=False), "#566573", 1.0, arrow=False))
    _tree_legend(scene, g)
    return scene


def _subtree_width(n: str, children: Mapping[str, list[str]], blocks: Mapping[str, _Block],
                   out: dict[str, float]) -> float:
    kids = [_subtree_width(c, children, blocks, out) for c in children[n]]
    out[n] = max(blocks[n].w, sum(kids) + _SIBLING_GAP * max(len(kids) - 1, 0))
    return out[n]


def _depth_rows(root: str, children: Mapping[str, list[str]], blocks: Mapping[str, _Block]
                ) -> list[float]:
    """The centre line of each depth: rows as tall as their tallest box."""
    heights: list[float] = []
    level = [root]
    while level:
        heights.append(max(blocks[n].h for n in level))
        level = [c for n in level for c in children[n]]
    ys, top = [], 0.0
    for h in heights:
        ys.append(top + h / 2)
        top += h + _DEPTH_GAP
    return ys


def _place_tree(n: str, left: float, depth: int, children: Mapping[str, list[str]],
                blocks: dict[str, _Block], widths: Mapping[str, float],
                depth_y: Sequence[float]) -> None:
    """Children side by side, centred in ``n``'s subtree; ``n`` over its children."""
    kids = children[n]
    span = sum(widths[c] for c in kids) + _SIBLING_GAP * max(len(kids) - 1, 0)
    x = left + (widths[n] - span) / 2
    for c in kids:
        _place_tree(c, x, depth + 1, children, blocks, widths, depth_y)
        x += widths[c] + _SIBLING_GAP
    b = blocks[n]
    centre = (blocks[kids[0]].x + blocks[kids[-1]].x) / 2 if kids else left + widths[n] / 2
    b.x = min(max(centre, left + b.w / 2), left + widths[n] - b.w / 2)
    b.y = depth_y[depth]


def _tree_legend(scene: _Scene, g: nx.DiGraph) -> None:
    x0, _, x1, y1 = _scene_rect(scene)
    names = {"sequence": "→ sequence", "selector": "? selector", "parallel": "⇉ parallel",
             "decorator": "◇ decorator", "action": "action", "condition": "condition"}
    used = {str(a.get("kind")) for _, a in g.nodes(data=True)} | {
        str(a.get("category")) for _, a in g.nodes(data=True)}
    entries: list[tuple[_Shape | str, str]] = [
        (_TREE_SHAPE[k], text) for k, text in names.items() if k in used]
    _legend(scene, entries, y1 + 22, (x0 + x1) / 2)
