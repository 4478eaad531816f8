"""Drawing figures from plain data: points with intervals, lines over categories, heat maps.

This module knows nothing about runs, sweeps or statistics: it is handed the
numbers to draw and draws them. :mod:`mapfocus.experiments.figures` turns a
sweep's rows into those numbers (restricted means, confidence intervals,
focus advantages) and calls the functions here, so the layer below the
experiments stays free of them and matplotlib stays in :mod:`mapfocus.viz`.

The pieces
    * :class:`Labels` -- the title and axis labels of one panel.
    * :class:`IntervalSeries` and :func:`interval_figure` -- one line per
      series of points ``(x, y)``, each with its confidence interval drawn as
      an error bar. A series that says how many of a point's runs were
      censored draws that point hollow and tags it ``"3/30 cens."``: its true
      mean is higher than drawn.
    * :class:`Line`, :class:`LinePanel` and :func:`category_lines_figure` --
      side-by-side panels of lines over named categories (``off``, ``0.5``,
      ``1`` ...), one colour per line, the same colour in every panel.
    * :class:`Heatmap` and :func:`diverging_heatmaps` -- side-by-side grids of
      values on a diverging colour map centred on zero, each cell written out.
    * :func:`save_figure` -- a figure as PNG and SVG, the same bytes for the
      same figure.

A figure is built, then saved::

    >>> on = IntervalSeries("on", "focus on", "#1f77b4", x=(2, 3), y=(50.0, 41.0),
    ...                     low=(45.0, 37.0), high=(55.0, 45.0))
    >>> fig = interval_figure([on], Labels("Completion", "team size (robots)", "time (s)"),
    ...                       xticks=(2, 3), note="mean, 95% CI")
    >>> [t.get_text() for t in fig.texts]
    ['mean, 95% CI']
    >>> fig.axes[0].get_title()
    'Completion'

Only the Agg canvas is used (no ``pyplot``), as in :mod:`mapfocus.viz.graphdraw`, so
drawing never touches the process's matplotlib backend. Texts carry a ``gid``
(``title``, ``xlabel``, ``ylabel``, ``legend``, ``note``, ``suptitle``,
``censored:KEY:I``, ``cell:KEY:I:J``; the second panel's labels are
``title2``, ``xlabel2``, ``ylabel2``) that the SVG keeps as element ids, so
tests can find them.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine

from mapfocus.errors import MapFocusError

__all__ = [
    "FigureDataError",
    "Heatmap",
    "IntervalSeries",
    "Labels",
    "Line",
    "LinePanel",
    "category_lines_figure",
    "diverging_heatmaps",
    "interval_figure",
    "save_figure",
]

PathLike = str | os.PathLike[str]
_SIZE = (7.0, 4.6)  # inches: a one-panel figure


class FigureDataError(MapFocusError, ValueError):
    """The data handed to a figure does not fit together (e.g. 3 x values for 2 y values)."""


# -- the data ----------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Labels:
    """What a panel says: its title and the labels of its x and y axes (with units)."""

    title: str
    xlabel: str
    ylabel: str


@dataclass(frozen=True, slots=True)
class IntervalSeries:
    """Points ``(x[i], y[i])``, each with its confidence interval ``[low[i], high[i]]``.

    ``key`` names the series in the gids of its texts, ``label`` in the
    legend. A bound that is NaN (an interval of one run) draws no bar on that
    side. ``censored`` -- ``(censored runs, runs)`` per point, or None when the
    measure cannot be censored -- makes a point with censored runs hollow and
    tagged; the tag goes above the point when ``tag_above``, else below, so
    two series' tags keep apart. ``dodge`` shifts the series along x so that
    two series at the same x do not hide each other's bars.

    >>> IntervalSeries("on", "on", "blue", x=(1, 2), y=(3.0,), low=(2.0,), high=(4.0,))
    Traceback (most recent call last):
    ...
    mapfocus.viz.figures.FigureDataError: series 'on': 2 x values, but 1 y, 1 low, 1 high
    """

    key: str
    label: str
    color: str
    x: Sequence[float]
    y: Sequence[float]
    low: Sequence[float]
    high: Sequence[float]
    censored: Sequence[tuple[int, int]] | None = None
    dodge: float = 0.0
    tag_above: bool = True

    def __post_init__(self) -> None:
        lengths = [len(self.y), len(self.low), len(self.high)]
        what = ["y", "low", "high"]
        if self.censored is not None:
            lengths.append(len(self.censored))
            what.append("censored")
        if any(n != len(self.x) for n in lengths):
            told = ", ".join(f"{n} {w}" for n, w in zip(lengths, what, strict=True))
            raise FigureDataError(f"series {self.key!r}: {len(self.x)} x values, but {told}")


@dataclass(frozen=True, slots=True)
class Line:
    """One line of a :class:`LinePanel`: ``y[i]`` at category number ``x[i]``."""

    label: str
    x: Sequence[int]
    y: Sequence[float]

    def __post_init__(self) -> None:
        if len(self.x) != len(self.y):
            raise FigureDataError(f"line {self.label!r}: {len(self.x)} x values, "
                                  f"but {len(self.y)} y")


@dataclass(frozen=True, slots=True)
class LinePanel:
    """One panel of :func:`category_lines_figure`: its labels and its lines."""

    labels: Labels
    lines: Sequence[Line]


@dataclass(frozen=True, slots=True)
class Heatmap:
    """A grid of ``values`` (rows x columns, NaN for an empty cell) with named rows and columns.

    ``key`` names the grid in its cells' gids (``cell:KEY:ROW:COLUMN``);
    ``cell_format`` formats each value written in its cell.
    """

    key: str
    labels: Labels
    values: npt.ArrayLike
    xticklabels: Sequence[str]
    yticklabels: Sequence[str]
    colorbar_label: str
    cell_format: str = "+.0f"

    def grid(self) -> npt.NDArray[np.float64]:
        """The values as a 2-D float array, checked against the tick labels."""
        grid = np.asarray(self.values, dtype=np.float64)
        if grid.shape != (len(self.yticklabels), len(self.xticklabels)):
            raise FigureDataError(f"heat map {self.key!r}: values of shape {grid.shape}, but "
                                  f"{len(self.yticklabels)} row and {len(self.xticklabels)} "
                                  "column labels")
        return grid


# -- shared ------------------------------------------------------------------------------------
def _figure(size: tuple[float, float] = _SIZE) -> Figure:
    fig = Figure(figsize=size, dpi=100)
    # constrained layout, leaving a strip at the bottom for the note
    fig.set_layout_engine(ConstrainedLayoutEngine(rect=(0.0, 0.04, 1.0, 0.96)))
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, out_dir: PathLike, stem: str) -> list[Path]:
    """Write ``fig`` as ``out_dir/stem.png`` and ``out_dir/stem.svg``; returns both paths.

    ``out_dir`` is made if missing. No dates, versions or random ids are
    written, so the same figure gives the same bytes.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for suffix in (".png", ".svg"):
        path = out / f"{stem}{suffix}"
        metadata: dict[str, Any] = {"Date": None} if suffix == ".svg" else {"Software": None}
        # a fixed salt: the SVG's generated ids are the same from run to run
        with matplotlib.rc_context({"svg.hashsalt": "mapfocus"}):
            fig.savefig(path, format=suffix[1:], metadata=metadata)
        paths.append(path)
    return paths


def _label(ax: Axes, labels: Labels, gid_suffix: str = "") -> None:
    ax.set_title(labels.title).set_gid("title" + gid_suffix)
    ax.set_xlabel(labels.xlabel).set_gid("xlabel" + gid_suffix)
    ax.set_ylabel(labels.ylabel).set_gid("ylabel" + gid_suffix)
    ax.grid(True, alpha=0.3)


def _legend(ax: Axes, **kw: Any) -> None:
    ax.legend(**kw).set_gid("legend")


def _note(fig: Figure, text: str) -> None:
    """The small grey line at the bottom that says what the points are."""
    fig.text(0.01, 0.002, text, fontsize=7, color="dimgray", ha="left",
             va="bottom").set_gid("note")


# -- points with intervals ---------------------------------------------------------------------
def _bars(s: IntervalSeries) -> list[list[float]]:
    """Error bar lengths below and above each point; an unknown bound draws none."""
    below = [y - lo if not math.isnan(lo) else 0.0 for y, lo in zip(s.y, s.low, strict=True)]
    above = [hi - y if not math.isnan(hi) else 0.0 for y, hi in zip(s.y, s.high, strict=True)]
    return [below, above]


def _censored_points(ax: Axes, s: IntervalSeries, xs: Sequence[float]) -> bool:
    """Filled points, hollow tagged ones where runs were censored; True if any were."""
    assert s.censored is not None
    ys = list(s.y)
    full = [i for i, (c, _) in enumerate(s.censored) if c == 0]
    part = [i for i, (c, _) in enumerate(s.censored) if c > 0]
    ax.plot([xs[i] for i in full], [ys[i] for i in full], "o", color=s.color, ms=6)
    if not part:
        return False
    ax.plot([xs[i] for i in part], [ys[i] for i in part], "o", mfc="white",
            mec=s.color, mew=1.5, ms=7)
    for i in part:
        censored, runs = s.censored[i]
        ax.annotate(f"{censored}/{runs} cens.", (xs[i], ys[i]), textcoords="offset points",
                    xytext=(4, 6 if s.tag_above else -12), fontsize=7,
                    color=s.color).set_gid(f"censored:{s.key}:{i}")
    return True


def interval_figure(series: Sequence[IntervalSeries], labels: Labels, *,
                    xticks: Sequence[float], note: str, y_from_zero: bool = False) -> Figure:
    """One panel, a line per series: each point with its confidence interval as an error bar.

    A series with ``censored`` counts draws its line without markers, then
    its points filled, or hollow and tagged where runs were censored; the
    legend then explains the hollow points. A series without draws a marker
    at every point. ``y_from_zero`` pins the y axis at 0 (for rates, which
    cannot be negative). ``note`` is written small at the bottom: say there
    what the points and intervals are.
    """
    fig = _figure()
    ax = fig.add_subplot()
    any_censored = False
    for s in series:
        xs = [x + s.dodge for x in s.x]
        if s.censored is None:
            ax.errorbar(xs, list(s.y), yerr=_bars(s), color=s.color, marker="o", capsize=3,
                        label=s.label)
            continue
        ax.errorbar(xs, list(s.y), yerr=_bars(s), color=s.color, marker="none", capsize=3,
                    lw=1.5, label=s.label)
        any_censored = _censored_points(ax, s, xs) or any_censored
    ax.set_xticks(list(xticks))
    _label(ax, labels)
    if y_from_zero:
        ax.set_ylim(bottom=0)
    if any_censored:  # a legend entry for the hollow points, which have no series of their own
        ax.plot([], [], "o", mfc="white", mec="gray", label="some runs censored at the limit")
    _legend(ax, fontsize=8)
    _note(fig, note)
    return fig


# -- lines over categories ---------------------------------------------------------------------
def category_lines_figure(categories: Sequence[str], panels: Sequence[LinePanel], *,
                          title: str, note: str, shaded: Sequence[int] = (),
                          size: tuple[float, float] = (10.0, 4.4)) -> Figure:
    """Panels side by side, each with lines over the same ``categories`` on x.

    Line ``j`` of every panel has the ``j``-th colour of a sequential map
    (viridis), so one thing (a team size, say) has one colour throughout; the
    legend, in the last panel, names them. The categories numbered in
    ``shaded`` get a grey band (a reference column, e.g. "off"). ``title``
    is the figure's, above the panels.
    """
    fig = _figure(size)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    cmap = matplotlib.colormaps["viridis"]
    for number, (ax, panel) in enumerate(zip(axes, panels, strict=True)):
        for j, line in enumerate(panel.lines):
            ax.plot(list(line.x), list(line.y), "o-",
                    color=cmap(j / max(1, len(panel.lines) - 1)), label=line.label)
        ax.set_xticks(range(len(categories)), list(categories))
        for i in shaded:
            ax.axvspan(i - 0.3, i + 0.3, color="0.92", zorder=0)
        _label(ax, panel.labels, "" if number == 0 else str(number + 1))
    _legend(axes[-1], fontsize=7, ncols=2)
    fig.suptitle(title).set_gid("suptitle")
    _note(fig, note)
    return fig


# -- heat maps ---------------------------------------------------------------------------------
def _heatmap(fig: Figure, ax: Axes, heatmap: Heatmap, gid_suffix: str) -> None:
    grid = heatmap.grid()
    # symmetric limits around 0: the colour says the sign, its depth the size
    span = float(np.nanmax(np.abs(grid))) if np.isfinite(grid).any() else 1.0
    span = span or 1.0
    im = ax.imshow(grid, cmap="RdBu", norm=TwoSlopeNorm(0.0, -span, span), aspect="auto")
    rows, columns = grid.shape
    for i in range(rows):
        for j in range(columns):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, format(grid[i, j], heatmap.cell_format), ha="center",
                        va="center", fontsize=7,
                        color="black").set_gid(f"cell:{heatmap.key}:{i}:{j}")
    ax.set_xticks(range(columns), list(heatmap.xticklabels))
    ax.set_yticks(range(rows), list(heatmap.yticklabels))
    ax.set_title(heatmap.labels.title).set_gid("title" + gid_suffix)
    ax.set_xlabel(heatmap.labels.xlabel).set_gid("xlabel" + gid_suffix)
    ax.set_ylabel(heatmap.labels.ylabel).set_gid("ylabel" + gid_suffix)
    fig.colorbar(im, ax=ax, shrink=0.9).set_label(heatmap.colorbar_label)


def diverging_heatmaps(heatmaps: Sequence[Heatmap], *, note: str) -> Figure:
    """Heat maps side by side, blue above zero and red below, each cell's value written in it.

    Each map's colours span ``[-m, m]``, ``m`` its largest absolute value, so
    white is zero in every map; each has its own colour bar. The figure grows
    with the first map's number of rows and columns.
    """
    if not heatmaps:
        raise FigureDataError("no heat maps to draw")
    rows, columns = heatmaps[0].grid().shape
    fig = _figure((len(heatmaps) * (0.5 * columns + 2.5), 2.5 + 0.45 * rows))
    axes = fig.subplots(1, len(heatmaps), squeeze=False)[0]
    for number, (ax, heatmap) in enumerate(zip(axes, heatmaps, strict=True)):
        _heatmap(fig, ax, heatmap, "" if number == 0 else str(number + 1))
    _note(fig, note)
    return fig
