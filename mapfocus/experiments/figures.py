"""Figures of a sweep: Fig. 6 and Fig. 7 of the paper, behaviour switches, Fig. 3 measured.

Every function takes plain rows (see :mod:`mapfocus.experiments.report`) and an output
directory, writes PNG and SVG files and returns their paths; nothing is
written when the rows do not support the figure. :func:`plot_all` draws
whatever the rows support.

This module computes what is drawn -- restricted means, confidence intervals,
focus advantages -- with :mod:`mapfocus.experiments.stats` and
:mod:`mapfocus.experiments.report`, and hands the numbers to
:mod:`mapfocus.viz.figures`, which draws them; it never touches matplotlib
itself.

What the points are
    Times (first item home, mission completion) are right-censored at the
    time limit, so the points are **Kaplan-Meier restricted means** up to the
    limit (the mean of ``min(T, limit)``) with 95% intervals built on the
    logit of mean / limit (:func:`~mapfocus.experiments.stats.rm_interval_in_support`),
    which stay between 0 and the limit (a symmetric t interval of 3 seeds
    reached -200 s for a time to the first delivery). A point with
    censored runs is drawn hollow and labelled with the count ("3/30 cens."),
    since its true mean is higher than drawn. Behaviour switches per
    robot-minute are plain means with t intervals.

Rows from different ``(content_hash, code_hash)`` groups are never drawn in
one figure: the single-figure functions refuse them, and :func:`plot_all`
draws each group into its own subdirectory::

    >>> from mapfocus.testing import synthetic_rows
    >>> a = synthetic_rows(seed=1, seeds=2, sizes=[2, 3], content_hash="a" * 16)
    >>> b = synthetic_rows(seed=2, seeds=2, sizes=[2, 3], content_hash="b" * 16)
    >>> fig6(a + b, "unused")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: fig6: the rows come from 2 different (content hash, code hash) groups ...
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from mapfocus.experiments import stats
from mapfocus.experiments.report import (
    COMPLETION,
    FIRST,
    Row,
    Setting,
    ablation_label,
    by_size,
    group_rows,
    rate_label,
    settings,
    single_group,
    switches_per_robot_minute,
    tau_of,
    times,
)
from mapfocus.viz.figures import (
    Heatmap,
    IntervalSeries,
    Labels,
    Line,
    LinePanel,
    category_lines_figure,
    diverging_heatmaps,
    interval_figure,
    save_figure,
)

__all__ = ["COLORS", "LABELS", "advantage_atlas", "advantage_map", "fig6", "fig7", "plot_all",
           "strength_curve", "switches"]

PathLike = str | os.PathLike[str]
#: The colour of each focus condition in every figure.
COLORS = {"on": "#1f77b4", "off": "#d62728"}
#: The legend's name of each focus condition.
LABELS = {"on": "Map Focuser on", "off": "Map Focuser off (IsLocal always true)"}
_TEAM_SIZE = "team size (robots)"
_SWITCHES = "behaviour switches per robot-minute (1/min)"
_STRENGTH = "focus strength (off = no focus)"
#: Focus on left of each team size, off right: the two intervals do not hide each other.
_DODGE = {"on": -0.06, "off": 0.06}


def _stem(name: str, s: Setting, many: bool) -> str:
    return f"{name}_{s.slug}" if many else name


def _base_settings(rows: Sequence[Row], what: str) -> list[Setting]:
    return settings(single_group(rows, what))


def _sizes(s: Setting) -> list[int]:
    """The team sizes run with focus on or off."""
    return sorted(set(by_size(s.on)) | set(by_size(s.off)))


# -- Fig. 6 and Fig. 7: times vs team size -----------------------------------------------------
def _time_series(s: Setting, field: str, tau: float) -> list[IntervalSeries]:
    """Per focus condition, the KM restricted mean of ``field`` at each team size."""
    out = []
    for focus, rows in (("on", s.on), ("off", s.off)):
        groups = by_size(rows)
        if not groups:
            continue
        means = [stats.km_restricted_mean(*times(rs, field), tau=tau) for rs in groups.values()]
        # Intervals on the logit of mean / limit: a time cannot be drawn below 0
        # or above the limit, as a symmetric t interval of 3 seeds once was.
        bounds = [stats.rm_interval_in_support(r) for r in means]
        out.append(IntervalSeries(
            key=focus, label=LABELS[focus], color=COLORS[focus], x=list(groups),
            y=[r.estimate for r in means], low=[lo for lo, _ in bounds],
            high=[hi for _, hi in bounds], censored=[(r.censored, r.n) for r in means],
            dodge=_DODGE[focus], tag_above=focus == "on"))
    return out


def _times_plots(rows: Sequence[Row], out_dir: PathLike, name: str, field: str, title: str,
                 ylabel: str) -> list[Path]:
    sets = [s for s in _base_settings(rows, name) if s.on or s.off]
    paths: list[Path] = []
    for s in sets:
        tau = tau_of(list(s.on) + list(s.off))
        fig = interval_figure(
            _time_series(s, field, tau), Labels(title, _TEAM_SIZE, ylabel), xticks=_sizes(s),
            note=f"KM restricted mean to the {tau:g} s limit; 95% CI on logit(mean/limit), "
                 f"within [0, limit]; {s.label}")
        paths += save_figure(fig, out_dir, _stem(name, s, len(sets) > 1))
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


# -- behaviour switches vs team size -----------------------------------------------------------
def _switch_series(s: Setting) -> list[IntervalSeries]:
    """Per focus condition, the mean switches per robot-minute at each team size."""
    out = []
    for focus, rows in (("on", s.on), ("off", s.off)):
        groups = by_size(rows)
        if not groups:
            continue
        cis = [stats.mean_ci([switches_per_robot_minute(r) for r in rs])
               for rs in groups.values()]
        out.append(IntervalSeries(
            key=focus, label=LABELS[focus], color=COLORS[focus], x=list(groups),
            y=[c[0] for c in cis], low=[c[1] for c in cis], high=[c[2] for c in cis]))
    return out


def switches(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """Behaviour switches per robot-minute vs team size, focus on and off."""
    sets = [s for s in _base_settings(rows, "switches") if s.on or s.off]
    paths: list[Path] = []
    for s in sets:
        fig = interval_figure(
            _switch_series(s), Labels("Behaviour switches per robot-minute", _TEAM_SIZE,
                                      _SWITCHES),
            xticks=_sizes(s), note=f"mean, 95% CI; {s.label}", y_from_zero=True)
        paths += save_figure(fig, out_dir, _stem("switches", s, len(sets) > 1))
    return paths


# -- Fig. 3 measured: focus strength -----------------------------------------------------------
def _strength_columns(at: Sequence[Row], strengths: Sequence[float]
                      ) -> list[tuple[str, list[Row]]]:
    """The x categories: focus off, then each strength of the focus-on runs, weak to strong."""
    columns: list[tuple[str, list[Row]]] = [("off", [r for r in at if r["focus"] == "off"])]
    columns += [(f"{v:g}", [r for r in at if r["focus"] == "on"
                            and r.get("strength") is not None and float(r["strength"]) == v])
                for v in strengths]
    return columns


def _strength_lines(at: Sequence[Row], columns: Sequence[tuple[str, list[Row]]],
                    tau: float) -> tuple[list[Line], list[Line]]:
    """Per team size, completion (KM restricted mean) and mean switches in each column."""
    completion, switching = [], []
    for k in sorted({int(r["robots"]) for r in at}):
        xs, yt, ys = [], [], []
        for i, (_, rs) in enumerate(columns):
            here = [r for r in rs if int(r["robots"]) == k]
            if not here:
                continue
            xs.append(i)
            yt.append(stats.km_restricted_mean(*times(here, COMPLETION), tau=tau).estimate)
            ys.append(float(np.mean([switches_per_robot_minute(r) for r in here])))
        completion.append(Line(f"{k} robots", xs, yt))
        switching.append(Line(f"{k} robots", list(xs), ys))
    return completion, switching


def _strength_figures(rows: Sequence[Row]) -> list[tuple[float | None, list[Row], list[float]]]:
    """``(compute rate, its un-ablated rows, strengths)`` for each rate with two strengths."""
    base = [r for r in rows if not ablation_label(r)]
    rates = sorted({r.get("compute_rate") for r in base},
                   key=lambda v: (0, 0.0) if v is None else (1, float(v)))
    todo = []
    for rate in rates:
        at = [r for r in base if r.get("compute_rate") == rate]
        strengths = sorted({float(r["strength"]) for r in at
                            if r["focus"] == "on" and r.get("strength") is not None})
        if len(strengths) >= 2:
            todo.append((rate, at, strengths))
    return todo


def strength_curve(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """Fig. 3 measured: focus strength (off, then weak to strong) vs completion and switches.

    One line per team size; drawn for each compute rate whose focus-on runs
    have at least two strengths.
    """
    todo = _strength_figures(single_group(rows, "strength_curve"))
    paths: list[Path] = []
    for rate, at, strengths in todo:
        tau = tau_of(at)
        columns = _strength_columns(at, strengths)
        completion, switching = _strength_lines(at, columns, tau)
        fig = category_lines_figure(
            [c for c, _ in columns],
            [LinePanel(Labels("Completion time vs focus strength", _STRENGTH,
                              "mission completion time (s)"), completion),
             LinePanel(Labels("Behaviour switches vs focus strength", _STRENGTH, _SWITCHES),
                       switching)],
            title="Fig. 3 measured: reactive (weak focus) to deliberative (strong focus)",
            note=f"completion: KM restricted mean up to {tau:g} s; switches: mean; "
                 f"compute rate {rate_label(rate)}",
            shaded=[0])  # the "off" column
        many = len(todo) > 1
        stem = f"strength_rate-{'free' if rate is None else f'{rate:g}'}" if many else "strength"
        paths += save_figure(fig, out_dir, stem)
    return paths


# -- the focus advantage over team size x compute rate -----------------------------------------
def _advantage_grid(sets: Sequence[Setting], sizes: Sequence[int],
                    field: str) -> npt.NDArray[np.float64]:
    """Off minus on (KM restricted means, s) per setting (row) and team size (column)."""
    grid = np.full((len(sets), len(sizes)), np.nan)
    for i, s in enumerate(sets):
        tau = tau_of(list(s.on) + list(s.off))
        on_s, off_s = by_size(s.on), by_size(s.off)
        for j, k in enumerate(sizes):
            if k in on_s and k in off_s:
                a = stats.km_restricted_mean(*times(on_s[k], field), tau=tau).estimate
                b = stats.km_restricted_mean(*times(off_s[k], field), tau=tau).estimate
                grid[i, j] = b - a
    return grid


def _advantage_figure(sets: Sequence[Setting], ylabels: Sequence[str], out_dir: PathLike,
                      stem: str, ylabel: str, note: str) -> list[Path]:
    sizes = sorted({k for s in sets for k in set(by_size(s.on)) & set(by_size(s.off))})
    maps = [Heatmap(key=field, labels=Labels(f"Focus advantage: {what}", _TEAM_SIZE, ylabel),
                    values=_advantage_grid(sets, sizes, field),
                    xticklabels=[str(k) for k in sizes], yticklabels=list(ylabels),
                    colorbar_label="off − on (s); > 0: focus faster")
            for field, what in ((COMPLETION, "mission completion"), (FIRST, "first item home"))]
    return save_figure(diverging_heatmaps(maps, note=note), out_dir, stem)


def _setting_label(s: Setting) -> str:
    return (rate_label(s.compute_rate)
            + ("" if s.strength is None else f", str. {s.strength:g}")
            + "".join(f", {k.rpartition('.')[2]} {v}" for k, v in s.regime))


def advantage_atlas(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """The advantage map over every regime of several sweeps at once: a row
    per (scenario, code) group and un-ablated setting, labelled with its
    scenario and setting (team size x compute rate x load x ...); the cells
    as in :func:`advantage_map`. Groups are drawn side by side, never
    pooled: each row's on and off runs come from one group. [] for one group.
    """
    groups = group_rows(rows)
    if len(groups) < 2:
        return []
    sets, labels = [], []
    for (_, code), rs in groups.items():
        # the code hash tells apart sweeps of one scenario run at different commits
        scen = "+".join(sorted({str(r["scenario"]) for r in rs})) + f" @{code[:7]}"
        for s in settings(rs):
            if s.on and s.off:
                sets.append(s)
                labels.append(f"{scen}: {_setting_label(s)}")
    if not sets:
        return []
    return _advantage_figure(sets, labels, out_dir, "advantage_atlas",
                             "scenario: compute rate, strength, regime",
                             "every regime of the stores given; KM restricted means up to each "
                             "sweep's limit; blue: focus helps, red: focus hurts (tests in the "
                             "report)")


def advantage_map(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """Heatmap of the focus advantage over team size x compute rate (and strength,
    and regime: background traffic, dynamic items...).

    Cell: Kaplan-Meier restricted mean off minus on (s); blue where focus is
    faster, red where it is slower. Left: completion, right: first item home.
    """
    sets = [s for s in _base_settings(rows, "advantage_map") if s.on and s.off]
    if not sets:
        return []
    return _advantage_figure(sets, [_setting_label(s) for s in sets], out_dir,
                             "advantage_map", "compute rate (work units/s), strength, regime",
                             "KM restricted means up to the time limit; blue: focus helps, "
                             "red: focus hurts (tests in the report)")


def plot_all(rows: Sequence[Row], out_dir: PathLike) -> list[Path]:
    """Every figure the rows support; one subdirectory per (content, code) hash
    group if several, and then :func:`advantage_atlas` over them all."""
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
    return paths + advantage_atlas(rows, out_dir)
