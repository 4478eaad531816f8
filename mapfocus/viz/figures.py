"""Figures of a sweep: Fig. 6 and Fig. 7 of the paper, behaviour switches, Fig. 3 measured.

Every function takes plain rows (see :mod:`mapfocus.experiments.report`) and an output
directory, writes PNG and SVG files and returns their paths; nothing is
written when the rows do not support the figure. :func:`plot_all` draws
whatever the rows support.

What the points are
    Times (first item home, mission completion) are right-censored at the
    time limit, so the points are **Kaplan-Meier restricted means** up to the
    limit (the mean of ``min(T, limit)``) with their 95% t-based intervals;
    without censoring that is the plain mean and its t interval. A point with
    censored runs is drawn hollow and labelled with the count ("3/30 cens."),
    since its true mean is higher than drawn. Behaviour switches per
    robot-minute are plain means with t intervals.

Rows from different ``(content_hash, code_hash)`` groups are never drawn in
one figure: the single-figure functions refuse them, and :func:`plot_all`
draws each group into its own subdirectory.

Only the Agg canvas is used (no ``pyplot``), as in :mod:`mapfocus.viz.graphdraw`. Texts
carry a ``gid`` (``title``, ``xlabel``, ``ylabel``, ``legend``, ``note``,
``cell:...``) that the SVG keeps as element ids. The core never imports this
module.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine

from mapfocus.experiments import stats
from mapfocus.experiments.report import (
    COMPLETION,
    FIRST,
    Row,
    Setting,
    by_size,
    group_rows,
    rate_label,
    settings,
    single_group,
    switches_per_robot_minute,
    tau_of,
    times,
)

__all__ = ["advantage_map", "fig6", "fig7", "plot_all", "strength_curve", "switches"]

PathLike = str | os.PathLike[str]
COLORS = {"on": "#1f77b4", "off": "#d62728"}
LABELS = {"on": "Map Focuser on", "off": "Map Focuser off (IsLocal always true)"}


def _figure(size: tuple[float, float] = (7.0, 4.6)) -> Figure:
    fig = Figure(figsize=size, dpi=100)
    # constrained layout, leaving a strip at the bottom for the note
    fig.set_layout_engine(ConstrainedLayoutEngine(rect=(0.0, 0.04, 1.0, 0.96)))
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, out_dir: PathLike, stem: str) -> list[Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for suffix in (".png", ".svg"):
        path = out / f"{stem}{suffix}"
        # no dates, versions or random ids: the same rows give the same bytes
        metadata: dict[str, Any] = {"Date": None} if suffix == ".svg" else {"Software": None}
        with matplotlib.rc_context({"svg.hashsalt": "mapfocus"}):
            fig.savefig(path, format=suffix[1:], metadata=metadata)
        paths.append(path)
    return paths


def _label(ax: Axes, title: str, xlabel: str, ylabel: str) -> None:
    ax.set_title(title).set_gid("title")
    ax.set_xlabel(xlabel).set_gid("xlabel")
    ax.set_ylabel(ylabel).set_gid("ylabel")
    ax.grid(True, alpha=0.3)


def _legend(ax: Axes, **kw: Any) -> None:
    leg = ax.legend(**kw)
    leg.set_gid("legend")


def _stem(name: str, s: Setting, many: bool) -> str:
    return f"{name}_{s.slug}" if many else name


def _base_settings(rows: Sequence[Row], what: str) -> list[Setting]:
    return settings(single_group(rows, what))


def _time_figure(s: Setting, field: str, title: str, ylabel: str) -> Figure:
    fig = _figure()
    ax = fig.add_subplot()
    tau = tau_of(list(s.on) + list(s.off))
    any_cens = False
    offsets = {"on": -0.06, "off": 0.06}
    for focus, rows in (("on", s.on), ("off", s.off)):
        groups = by_size(rows)
        if not groups:
            continue
        xs, ms, lo, hi, cens = [], [], [], [], []
        for k, rs in groups.items():
            r = stats.km_restricted_mean(*times(rs, field), tau=tau)
            xs.append(k + offsets[focus])
            ms.append(r.estimate)
            lo.append(r.estimate - r.low if not math.isnan(r.low) else 0.0)
            hi.append(r.high - r.estimate if not math.isnan(r.high) else 0.0)
            cens.append((r.censored, r.n))
        color = COLORS[focus]
        ax.errorbar(xs, ms, yerr=[lo, hi], color=color, marker="none", capsize=3, lw=1.5,
                    label=LABELS[focus])
        full = [i for i, (c, _) in enumerate(cens) if c == 0]
        part = [i for i, (c, _) in enumerate(cens) if c > 0]
        ax.plot([xs[i] for i in full], [ms[i] for i in full], "o", color=color, ms=6)
        if part:
            any_cens = True
            ax.plot([xs[i] for i in part], [ms[i] for i in part], "o", mfc="white",
                    mec=color, mew=1.5, ms=7)
            for i in part:
                ax.annotate(f"{cens[i][0]}/{cens[i][1]} cens.", (xs[i], ms[i]),
                            textcoords="offset points", xytext=(4, 6 if focus == "on" else -12),
                            fontsize=7, color=color).set_gid(f"censored:{focus}:{i}")
    sizes = sorted(set(by_size(s.on)) | set(by_size(s.off)))
    ax.set_xticks(sizes)
    _label(ax, title, "team size (robots)", ylabel)
    if any_cens:
        ax.plot([], [], "o", mfc="white", mec="gray", label="some runs censored at the limit")
    _legend(ax, fontsize=8)
    note = (f"Kaplan-Meier restricted mean up to the {tau:g} s limit, 95% CI; "
            f"{s.label}")
    fig.text(0.01, 0.002, note, fontsize=7, color="dimgray", ha="left",
             va="bottom").set_gid("note")
    return fig


def _times_plots(rows: Sequence[Row], out_dir: PathLike, name: str, field: str, title: str,
                 ylabel: str) -> list[Path]:
    sets = [s for s in _base_settings(rows, name) if s.on or s.off]
    paths: list[Path] = []
    for s in sets:
        fig = _time_figure(s, field, title, ylabel)
        paths += _save(fig, out_dir, _stem(name, s, len(sets) > 1))
    return paths


def fig6(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """Fig. 6: time to bring the first item home vs team size, focus on and off."""
    return _times_plots(rows, out_dir, "fig6", FIRST,
                        "Fig. 6: time to bring the first item home",
                        "time to first item home (s)")


def fig7(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """Fig. 7: mission completion time vs team size, focus on and off."""
    return _times_plots(rows, out_dir, "fig7", COMPLETION,
                        "Fig. 7: mission completion time", "mission completion time (s)")


def switches(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """Behaviour switches per robot-minute vs team size, focus on and off."""
    sets = [s for s in _base_settings(rows, "switches") if s.on or s.off]
    paths: list[Path] = []
    for s in sets:
        fig = _figure()
        ax = fig.add_subplot()
        for focus, rs_all in (("on", s.on), ("off", s.off)):
            groups = by_size(rs_all)
            if not groups:
                continue
            xs = list(groups)
            cis = [stats.mean_ci([switches_per_robot_minute(r) for r in rs])
                   for rs in groups.values()]
            ms = [c[0] for c in cis]
            err = [[0.0 if math.isnan(c[1]) else c[0] - c[1] for c in cis],
                   [0.0 if math.isnan(c[2]) else c[2] - c[0] for c in cis]]
            ax.errorbar(xs, ms, yerr=err, color=COLORS[focus], marker="o", capsize=3,
                        label=LABELS[focus])
        ax.set_xticks(sorted(set(by_size(s.on)) | set(by_size(s.off))))
        _label(ax, "Behaviour switches per robot-minute", "team size (robots)",
               "behaviour switches per robot-minute (1/min)")
        ax.set_ylim(bottom=0)
        _legend(ax, fontsize=8)
        fig.text(0.01, 0.002, f"mean, 95% CI; {s.label}", fontsize=7, color="dimgray",
                 ha="left", va="bottom").set_gid("note")
        paths += _save(fig, out_dir, _stem("switches", s, len(sets) > 1))
    return paths


def strength_curve(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """Fig. 3 measured: focus strength (off, then weak to strong) vs completion and switches.

    One line per team size; drawn for each compute rate whose focus-on runs
    have at least two strengths.
    """
    rows = single_group(rows, "strength_curve")
    base = [r for r in rows if not r.get("ablation")]
    rates = sorted({r.get("compute_rate") for r in base},
                   key=lambda v: (0, 0.0) if v is None else (1, float(v)))
    todo = []
    for rate in rates:
        at = [r for r in base if r.get("compute_rate") == rate]
        strengths = sorted({float(r["strength"]) for r in at
                            if r["focus"] == "on" and r.get("strength") is not None})
        if len(strengths) >= 2:
            todo.append((rate, at, strengths))
    paths: list[Path] = []
    for rate, at, strengths in todo:
        tau = tau_of(at)
        fig = _figure((10.0, 4.4))
        ax_t, ax_s = fig.subplots(1, 2)
        columns: list[tuple[str, list[Row]]] = [
            ("off", [r for r in at if r["focus"] == "off"])]
        columns += [(f"{v:g}", [r for r in at if r["focus"] == "on"
                                and r.get("strength") is not None and float(r["strength"]) == v])
                    for v in strengths]
        sizes = sorted({int(r["robots"]) for r in at})
        cmap = matplotlib.colormaps["viridis"]
        for j, k in enumerate(sizes):
            color = cmap(j / max(1, len(sizes) - 1))
            xt, yt, xs, ys = [], [], [], []
            for i, (_, rs) in enumerate(columns):
                here = [r for r in rs if int(r["robots"]) == k]
                if not here:
                    continue
                xt.append(i)
                yt.append(stats.km_restricted_mean(*times(here, COMPLETION), tau=tau).estimate)
                xs.append(i)
                ys.append(float(np.mean([switches_per_robot_minute(r) for r in here])))
            ax_t.plot(xt, yt, "o-", color=color, label=f"{k} robots")
            ax_s.plot(xs, ys, "o-", color=color, label=f"{k} robots")
        for ax in (ax_t, ax_s):
            ax.set_xticks(range(len(columns)), [c for c, _ in columns])
            ax.axvspan(-0.3, 0.3, color="0.92", zorder=0)
        _label(ax_t, "Completion time vs focus strength", "focus strength (off = no focus)",
               "mission completion time (s)")
        ax_s.set_title("Behaviour switches vs focus strength").set_gid("title2")
        ax_s.set_xlabel("focus strength (off = no focus)").set_gid("xlabel2")
        ax_s.set_ylabel("behaviour switches per robot-minute (1/min)").set_gid("ylabel2")
        ax_s.grid(True, alpha=0.3)
        _legend(ax_s, fontsize=7, ncols=2)
        fig.suptitle("Fig. 3 measured: reactive (weak focus) to deliberative (strong focus)"
                     ).set_gid("suptitle")
        fig.text(0.01, 0.002, f"completion: KM restricted mean up to {tau:g} s; switches: mean; "
                 f"compute rate {rate_label(rate)}", fontsize=7, color="dimgray",
                 ha="left", va="bottom").set_gid("note")
        many = len(todo) > 1
        stem = f"strength_rate-{'free' if rate is None else f'{rate:g}'}" if many else "strength"
        paths += _save(fig, out_dir, stem)
    return paths


def advantage_map(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """Heatmap of the focus advantage over team size x compute rate (and strength).

    Cell: Kaplan-Meier restricted mean off minus on (s); blue where focus is
    faster, red where it is slower. Left: completion, right: first item home.
    """
    sets = [s for s in _base_settings(rows, "advantage_map") if s.on and s.off]
    if not sets:
        return []
    sizes = sorted({k for s in sets for k in set(by_size(s.on)) & set(by_size(s.off))})
    fig = _figure((2.0 * (0.5 * len(sizes) + 2.5), 2.5 + 0.45 * len(sets)))
    axes = fig.subplots(1, 2)
    for ax, field, what in ((axes[0], COMPLETION, "mission completion"),
                            (axes[1], FIRST, "first item home")):
        grid = np.full((len(sets), len(sizes)), np.nan)
        for i, s in enumerate(sets):
            tau = tau_of(list(s.on) + list(s.off))
            on_s, off_s = by_size(s.on), by_size(s.off)
            for j, k in enumerate(sizes):
                if k in on_s and k in off_s:
                    a = stats.km_restricted_mean(*times(on_s[k], field), tau=tau).estimate
                    b = stats.km_restricted_mean(*times(off_s[k], field), tau=tau).estimate
                    grid[i, j] = b - a
        span = float(np.nanmax(np.abs(grid))) if np.isfinite(grid).any() else 1.0
        span = span or 1.0
        im = ax.imshow(grid, cmap="RdBu", norm=TwoSlopeNorm(0.0, -span, span), aspect="auto")
        for i in range(len(sets)):
            for j in range(len(sizes)):
                if np.isfinite(grid[i, j]):
                    ax.text(j, i, f"{grid[i, j]:+.0f}", ha="center", va="center", fontsize=7,
                            color="black").set_gid(f"cell:{field}:{i}:{j}")
        ax.set_xticks(range(len(sizes)), [str(k) for k in sizes])
        ax.set_yticks(range(len(sets)), [
            rate_label(s.compute_rate) + ("" if s.strength is None else f", str. {s.strength:g}")
            for s in sets])
        gid = "" if field == COMPLETION else "2"
        ax.set_title(f"Focus advantage: {what}").set_gid("title" + gid)
        ax.set_xlabel("team size (robots)").set_gid("xlabel" + gid)
        ax.set_ylabel("compute rate (Selector work units/s), strength").set_gid("ylabel" + gid)
        cb = fig.colorbar(im, ax=ax, shrink=0.9)
        cb.set_label("off − on (s); > 0: focus faster")
    fig.text(0.01, 0.002, "KM restricted means up to the time limit; blue: focus helps, "
             "red: focus hurts (tests in the report)", fontsize=7, color="dimgray",
             ha="left", va="bottom").set_gid("note")
    return _save(fig, out_dir, "advantage_map")


def plot_all(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """Every figure the rows support; one subdirectory per (content, code) hash group if several."""
    rows = list(rows)
    if not rows:
        return []
    groups = group_rows(rows)
    paths: list[Path] = []
    for (content, code), rs in groups.items():
        target = Path(out_dir)
        if len(groups) > 1:
            target = target / f"{content[:12]}-{code[:12]}"
        for draw in (fig6, fig7, switches, strength_curve, advantage_map):
            paths += draw(rs, target)
    return paths
