"""Figures: mapfocus.experiments.figures computes them from rows, mapfocus.viz.figures draws.

The first half checks the figures of a sweep (files written, texts present,
censoring marked, groups kept apart); the second the drawing functions on
plain numbers; the last that the layer packages load nothing heavy.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.collections import LineCollection
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D

from mapfocus.errors import MapFocusError
from mapfocus.experiments import figures as plots
from mapfocus.testing import synthetic_rows
from mapfocus.viz import figures as draw
from mapfocus.viz.figures import Heatmap, IntervalSeries, Labels, Line, LinePanel

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def rows() -> list[dict[str, object]]:
    return synthetic_rows(seed=1, seeds=3, sizes=[2, 3, 4, 5], strengths=[0.5, 1.0],
                          compute_rates=[None, 10.0], focus_gain={None: 0.0, 10.0: 0.6},
                          time_limit_s=900.0)


def _svg(path: Path) -> str:
    return path.with_suffix(".svg").read_text()


def test_plot_all_draws_every_figure(rows: list[dict[str, object]], tmp_path: Path) -> None:
    paths = plots.plot_all(rows, tmp_path)
    names = {p.name for p in paths}
    for stem in ("fig6_rate-free_strength-0.5", "fig7_rate-10_strength-1",
                 "switches_rate-free_strength-1", "strength_rate-free", "strength_rate-10",
                 "advantage_map"):
        assert {stem + ".png", stem + ".svg"} <= names
    for p in paths:
        assert p.exists() and p.stat().st_size > 1000
        if p.suffix == ".png":
            assert p.read_bytes()[:8] == PNG
        else:
            assert p.read_text().lstrip().startswith("<?xml")


def test_time_figures_have_titles_units_legend_and_mark_censoring(tmp_path: Path) -> None:
    rows = synthetic_rows(seed=2, seeds=4, sizes=[2, 3, 4], time_limit_s=1300.0)
    assert any(r["completion_s"] is None for r in rows)
    [png, svg] = plots.fig7(rows, tmp_path)
    assert (png.name, svg.name) == ("fig7.png", "fig7.svg")
    text = svg.read_text()
    for gid in ("title", "xlabel", "ylabel", "legend", "note"):
        assert f'id="{gid}"' in text
    assert 'id="censored:' in text  # hollow, labelled points where runs were censored
    [png6, _] = plots.fig6(rows, tmp_path)
    assert png6.read_bytes()[:8] == PNG
    assert 'id="title"' in _svg(png6)


def test_same_rows_same_bytes(tmp_path: Path) -> None:
    rows = synthetic_rows(seed=3, seeds=2, sizes=[2, 3])
    a = plots.switches(rows, tmp_path / "a")
    b = plots.switches(rows, tmp_path / "b")
    assert [p.read_bytes() for p in a] == [p.read_bytes() for p in b]


def test_figures_the_rows_do_not_support_are_skipped(tmp_path: Path) -> None:
    on_only = [r for r in synthetic_rows(seed=4, seeds=2, sizes=[2, 3]) if r["focus"] == "on"]
    assert plots.advantage_map(on_only, tmp_path) == []
    assert plots.strength_curve(on_only, tmp_path) == []  # one strength only
    assert len(plots.fig6(on_only, tmp_path)) == 2
    assert plots.plot_all([], tmp_path) == []


def test_groups_go_to_their_own_directories(tmp_path: Path) -> None:
    a = synthetic_rows(seed=5, seeds=2, sizes=[2, 3], content_hash="a" * 16)
    b = synthetic_rows(seed=6, seeds=2, sizes=[2, 3], content_hash="b" * 16)
    paths = plots.plot_all(a + b, tmp_path)
    # each group in its own directory; the atlas of both beside them (issue 16)
    assert {p.parent.name for p in paths if p.parent != tmp_path} == {
        "a" * 12 + "-" + "decade" * 2, "b" * 12 + "-" + "decade" * 2}
    assert sorted(p.name for p in paths if p.parent == tmp_path) == [
        "advantage_atlas.png", "advantage_atlas.svg"]


# -- drawing plain numbers ---------------------------------------------------------------------
LABELS = Labels("A title", "team size (robots)", "time (s)")


def _series(**kw: object) -> IntervalSeries:
    args: dict[str, object] = {"key": "on", "label": "on", "color": "#1f77b4", "x": (2, 3, 4),
                               "y": (10.0, 8.0, 6.0), "low": (9.0, 7.0, 5.5),
                               "high": (11.0, 9.5, 6.5)}
    return IntervalSeries(**{**args, **kw})  # type: ignore[arg-type]


def _bars(fig: object) -> list[tuple[float, float, float]]:
    """(x, bottom, top) of each error bar of the first series of the figure's first axes."""
    ax = fig.axes[0]  # type: ignore[attr-defined]
    [bars] = [c for c in ax.collections if isinstance(c, LineCollection)][:1]
    return [(float(s[0][0]), float(s[0][1]), float(s[1][1])) for s in bars.get_segments()]


finite = st.floats(-1e6, 1e6, allow_nan=False)


@settings(max_examples=25)
@given(st.lists(st.tuples(finite, st.floats(0, 1e5), st.floats(0, 1e5)), min_size=1,
                max_size=6), st.floats(-0.5, 0.5))
def test_error_bars_span_each_interval(points: list[tuple[float, float, float]],
                                       dodge: float) -> None:
    y = [p[0] for p in points]
    low = [p[0] - p[1] for p in points]
    high = [p[0] + p[2] for p in points]
    x = list(range(len(points)))
    fig = draw.interval_figure([_series(x=x, y=y, low=low, high=high, dodge=dodge)], LABELS,
                               xticks=x, note="n")
    for i, (bx, bottom, top) in enumerate(_bars(fig)):
        assert bx == pytest.approx(i + dodge)
        assert bottom == pytest.approx(low[i], abs=1e-6) and top == pytest.approx(high[i],
                                                                                  abs=1e-6)


def test_an_unknown_bound_draws_no_bar_on_its_side() -> None:
    fig = draw.interval_figure([_series(low=(math.nan, 7.0, 5.5), high=(11.0, 9.5, math.nan))],
                               LABELS, xticks=(2, 3, 4), note="n")
    assert _bars(fig) == [(2.0, 10.0, 11.0), (3.0, 7.0, 9.5), (4.0, 5.5, 6.0)]


def test_censored_points_are_hollow_tagged_and_explained() -> None:
    on = _series(censored=[(0, 5), (2, 5), (0, 5)], tag_above=True)
    off = _series(key="off", label="off", color="#d62728", censored=[(0, 5)] * 3,
                  tag_above=False)
    fig = draw.interval_figure([on, off], LABELS, xticks=(2, 3, 4), note="KM")
    ax = fig.axes[0]
    tags = {t.get_gid(): t.get_text() for t in ax.texts}
    assert tags == {"censored:on:1": "2/5 cens."}
    hollow = [ln for ln in ax.lines
              if ln.get_markerfacecolor() == "white" and len(ln.get_xdata())]
    assert [list(ln.get_xdata()) for ln in hollow] == [[3]]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert sorted(legend) == ["off", "on", "some runs censored at the limit"]
    plain = draw.interval_figure([off], LABELS, xticks=(2, 3, 4), note="KM")
    assert "some runs censored at the limit" not in [
        t.get_text() for t in plain.axes[0].get_legend().get_texts()]


def test_series_without_censoring_have_markers_and_rates_start_at_zero() -> None:
    fig = draw.interval_figure([_series()], LABELS, xticks=(2, 3, 4), note="n",
                               y_from_zero=True)
    ax = fig.axes[0]
    assert ax.get_ylim()[0] == 0
    [bars] = ax.containers
    line = bars.lines[0]  # the data line; the others are caps and bars
    assert isinstance(line, Line2D) and line.get_marker() == "o"
    assert [t.get_text() for t in ax.get_xticklabels()] == ["2", "3", "4"]
    assert (ax.get_title(), ax.get_xlabel(), ax.get_ylabel()) == (
        "A title", "team size (robots)", "time (s)")


def test_data_that_does_not_fit_is_a_clear_error() -> None:
    with pytest.raises(draw.FigureDataError, match=r"3 x values, but 3 y, 2 low, 3 high"):
        _series(low=(1.0, 2.0))
    with pytest.raises(MapFocusError, match="censored"):
        _series(censored=[(0, 1)])
    with pytest.raises(draw.FigureDataError, match="line 'a'"):
        Line("a", [0, 1], [1.0])
    bad = Heatmap("k", LABELS, np.zeros((2, 3)), ["a", "b"], ["r1", "r2"], "s")
    with pytest.raises(draw.FigureDataError, match=r"shape \(2, 3\), but 2 row and 2 column"):
        draw.diverging_heatmaps([bad], note="n")
    with pytest.raises(draw.FigureDataError, match="no heat maps"):
        draw.diverging_heatmaps([], note="n")


def test_lines_keep_their_colour_across_panels_and_the_reference_is_shaded() -> None:
    left = LinePanel(Labels("L", "strength", "s"), [Line("2 robots", [0, 1, 2], [3.0, 2.0, 1.0]),
                                                    Line("4 robots", [0, 2], [5.0, 4.0])])
    right = LinePanel(Labels("R", "strength", "1/min"),
                      [Line("2 robots", [0, 1, 2], [1.0, 1.5, 2.0]),
                       Line("4 robots", [0, 2], [0.5, 0.7])])
    fig = draw.category_lines_figure(["off", "0.5", "1"], [left, right], title="T", note="n",
                                     shaded=[0])
    a, b = fig.axes
    assert [ln.get_color() for ln in a.lines] == [ln.get_color() for ln in b.lines]
    assert a.lines[0].get_color() != a.lines[1].get_color()
    assert a.get_legend() is None and b.get_legend() is not None
    assert [t.get_text() for t in b.get_xticklabels()] == ["off", "0.5", "1"]
    assert b.title.get_gid() == "title2" and a.title.get_gid() == "title"
    [band] = a.patches
    assert band.get_x() == pytest.approx(-0.3) and band.get_width() == pytest.approx(0.6)


def test_heat_maps_centre_white_on_zero_and_write_finite_cells() -> None:
    values = np.array([[12.4, -3.0], [np.nan, 1.0]])
    maps = [Heatmap("completion_s", LABELS, values, ["2", "3"], ["free", "10 units/s"], "s"),
            Heatmap("first_delivery_s", LABELS, np.full((2, 2), np.nan), ["2", "3"],
                    ["free", "10 units/s"], "s")]
    fig = draw.diverging_heatmaps(maps, note="n")
    first, second = fig.axes[0], fig.axes[1]
    cells = {t.get_gid(): t.get_text() for t in first.texts}
    assert cells == {"cell:completion_s:0:0": "+12", "cell:completion_s:0:1": "-3",
                     "cell:completion_s:1:1": "+1"}
    [im] = [a for a in first.get_children() if isinstance(a, AxesImage)]
    assert (im.norm.vmin, im.norm.vcenter, im.norm.vmax) == (-12.4, 0.0, 12.4)
    [empty] = [a for a in second.get_children() if isinstance(a, AxesImage)]
    assert (empty.norm.vmin, empty.norm.vmax) == (-1.0, 1.0) and not second.texts
    assert fig.get_size_inches() == pytest.approx((2 * (0.5 * 2 + 2.5), 2.5 + 0.45 * 2))


def test_save_figure_writes_png_and_svg_the_same_bytes_each_time(tmp_path: Path) -> None:
    def one(where: Path) -> list[bytes]:
        fig = draw.interval_figure([_series()], LABELS, xticks=(2, 3, 4), note="n")
        paths = draw.save_figure(fig, where / "deep", "x")
        assert [p.name for p in paths] == ["x.png", "x.svg"]
        return [p.read_bytes() for p in paths]

    a, b = one(tmp_path / "a"), one(tmp_path / "b")
    assert a == b and a[0][:8] == PNG and b'id="note"' in a[1]


# -- the layer packages ------------------------------------------------------------------------
# (which layer may import which is import-linter's contract in pyproject.toml, checked by
# tests/test_architecture.py; what it cannot see is what a package loads when imported)
@pytest.mark.slow
def test_the_layer_packages_load_no_heavy_library() -> None:
    code = ("import sys, mapfocus.viz, mapfocus.experiments; "
            "print(sorted(m for m in ('matplotlib', 'dask', 'scipy', 'pyarrow') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout
    assert out.strip() == "[]"


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(1.0, 400.0), min_size=2, max_size=4),
       st.lists(st.booleans(), min_size=4, max_size=4))
def test_time_intervals_stay_within_zero_and_the_limit(done: list[float],
                                                       censor: list[bool]) -> None:
    """Fig. 6/7 intervals (issue 16): within [0, limit] for any sample, even
    3 seeds, where the symmetric t interval leaves the support."""
    from mapfocus.experiments import stats

    limit = 400.0
    ev = [not c for c in censor[:len(done)]]
    rm = stats.km_restricted_mean([t if e else limit for t, e in zip(done, ev, strict=True)],
                                  ev, tau=limit)
    low, high = stats.rm_interval_in_support(rm)
    if math.isnan(low):
        return
    assert 0.0 <= low <= rm.estimate <= high <= limit


def test_fig6_of_three_seeds_draws_no_negative_time() -> None:
    from mapfocus.experiments import stats
    from mapfocus.experiments.report import settings as run_settings
    from mapfocus.experiments.report import tau_of, times

    rows = synthetic_rows(seed=3, seeds=3, sizes=[2, 4, 6], fail_rate=0.0)
    spread = iter([5.0, 10.0, 390.0])  # 3 seeds far apart: the t interval goes below 0
    for r in rows:
        if r["robots"] == 2 and r["focus"] == "on":
            r["first_delivery_s"] = next(spread)
    s = next(x for x in run_settings(rows) if x.on and x.off)
    tau = tau_of(list(s.on) + list(s.off))
    two = [r for r in s.on if r["robots"] == 2]
    assert stats.km_restricted_mean(*times(two, "first_delivery_s"), tau=tau).low < 0
    series = plots._time_series(s, "first_delivery_s", tau)
    assert all(0.0 <= lo <= y <= hi <= tau for ser in series
               for lo, y, hi in zip(ser.low, ser.y, ser.high, strict=True))
