"""The Markdown report of a sweep: tables behind the figures, the paper's claims tested.

:func:`report` takes plain rows (one flat dict per simulated run, the fields of
``mapfocus run --json`` plus the sweep's parameters, see ``docs/experiments.md``)
and returns Markdown. The tests and the rule for calling each claim
REPRODUCED are fixed in advance in ``docs/experiments.md`` (section
"Statistics, fixed in advance") and implemented here without options beyond
``alpha``:

1. *Focus on brings the first item home sooner*: per team size, Gehan's
   one-sided test (on faster than off) of the time to first delivery, Holm
   across team sizes, and the stratified Gehan test pooled over sizes.
   REPRODUCED when the pooled test rejects and the Holm-adjusted per-size
   tests reject for more than half of the team sizes.
2. *That advantage grows with team size*: the linear-trend contrast of the
   per-size advantage (Kaplan-Meier restricted mean off minus on) is positive
   (one-sided z-test with the restricted means' variances), and the fitted
   advantage at the largest team is positive.
3. *Completion time falls as the team grows* (focus on): the censoring-aware
   trend test :func:`mapfocus.experiments.stats.trend_test`, one-sided.
4. *Even teams do better than odd* (focus on): :func:`mapfocus.experiments.stats.parity_test`
   on residuals of a non-increasing isotonic fit of completion time against
   team size, one-sided.

Rows are never pooled across ``(content_hash, code_hash)``: each group gets
its own section (or pass ``content_hash``/``code_hash`` to pick one). Within a
group, runs are split by *setting*: ablation label, compute rate and focus
strength; the claims are evaluated at every setting of the un-ablated rows
(``ablation == ""``), each reported on its own, none chosen after the fact.

:func:`mapfocus.testing.synthetic_rows` makes seeded rows with known effects (for tests and for
trying the report without running a sweep).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np

from mapfocus.experiments import stats

__all__ = [
    "Row",
    "Setting",
    "ablation_label",
    "claims",
    "group_rows",
    "paired_differences",
    "regime_of",
    "report",
    "settings",
    "switches_per_robot_minute",
    "times",
    "verdict_table",
]

Row: TypeAlias = Mapping[str, Any]
GroupKey: TypeAlias = tuple[str, str]

FIRST = "first_delivery_s"
COMPLETION = "completion_s"
MEASURES = {FIRST: "time to first item home", COMPLETION: "mission completion time"}


# --------------------------------------------------------------------------- rows

def group_rows(rows: Iterable[Row]) -> dict[GroupKey, list[Row]]:
    """Rows by ``(content_hash, code_hash)``, in order of first appearance."""
    out: dict[GroupKey, list[Row]] = {}
    for row in rows:
        out.setdefault((str(row["content_hash"]), str(row["code_hash"])), []).append(row)
    return out


def single_group(rows: Sequence[Row], what: str) -> list[Row]:
    """The rows, if they all share one ``(content_hash, code_hash)``; else a clear error."""
    groups = group_rows(rows)
    if len(groups) > 1:
        listed = ", ".join(f"{c[:12]}/{k[:12]}" for c, k in groups)
        raise ValueError(
            f"{what}: the rows come from {len(groups)} different (content hash, code hash) "
            f"groups ({listed}); results of different scenario/rule files or code are never "
            "mixed -- select one group's rows (see mapfocus.experiments.report.group_rows)")
    return list(rows)


def times(rows: Sequence[Row], field: str) -> tuple[np.ndarray[Any, np.dtype[np.float64]],
                                                  np.ndarray[Any, np.dtype[np.bool_]]]:
    """Times of ``field`` and event flags: a missing time is censored at ``time_limit_s``."""
    t = np.array([float(r[field]) if r.get(field) is not None else float(r["time_limit_s"])
                  for r in rows], dtype=np.float64)
    e = np.array([r.get(field) is not None for r in rows], dtype=np.bool_)
    return t, e


def tau_of(rows: Sequence[Row]) -> float:
    """The horizon of the restricted means: the smallest time limit among the rows."""
    return min(float(r["time_limit_s"]) for r in rows)


def switches_per_robot_minute(row: Row) -> float:
    """Behaviour switches of all robots per robot per simulated minute."""
    minutes = float(row["sim_time_s"]) / 60.0
    return float(row["behaviour_switches"]) / (int(row["robots"]) * minutes) if minutes else 0.0


def by_size(rows: Iterable[Row]) -> dict[int, list[Row]]:
    out: dict[int, list[Row]] = {}
    for r in rows:
        out.setdefault(int(r["robots"]), []).append(r)
    return dict(sorted(out.items()))


@dataclass(frozen=True)
class Setting:
    """The runs of one condition: focus-on and focus-off rows that are compared."""

    ablation: str
    compute_rate: float | None
    strength: float | None
    on: tuple[Row, ...]
    off: tuple[Row, ...]
    #: The other overrides the runs share (:func:`regime_of`): background
    #: traffic, dynamic items, metric variants...; () for none.
    regime: tuple[tuple[str, str], ...] = ()

    @property
    def label(self) -> str:
        parts = [f"compute rate {rate_label(self.compute_rate)}"]
        if self.strength is not None:
            parts.append(f"strength {self.strength:g}")
        if self.ablation:
            parts.append(f"ablation {self.ablation!r}")
        parts += [f"{k} {v}" for k, v in self.regime]
        return ", ".join(parts)

    @property
    def slug(self) -> str:
        rate = "free" if self.compute_rate is None else f"{self.compute_rate:g}"
        out = f"rate-{rate}"
        if self.strength is not None:
            out += f"_strength-{self.strength:g}"
        if self.ablation:
            out += "_" + "".join(c if c.isalnum() or c in "-." else "-" for c in self.ablation)
        for k, v in self.regime:
            out += "_" + "".join(c if c.isalnum() or c in "-." else "-" for c in f"{k}-{v}")
        return out


#: Overrides that are not a regime: the time limit (censoring), and those the
#: report has fields for already.
_NOT_REGIME = frozenset({"time_limit", "compute_rate", "focus_exempt", "ablation", "strength"})


def regime_of(row: Row) -> tuple[tuple[str, str], ...]:
    """The overrides of a run (its ``extra``) that make a regime, as sorted
    ``(name, JSON value)`` pairs: runs of different regimes are never compared.

    >>> regime_of({"extra": {"time_limit": 600.0, "background_traffic.rate": 20.0}})
    (('background_traffic.rate', '20.0'),)
    >>> regime_of({"extra": {}}), regime_of({})
    ((), ())
    """
    extra = row.get("extra") or {}
    if not isinstance(extra, Mapping):
        return ()
    return tuple(sorted((str(k), json.dumps(v, sort_keys=True)) for k, v in extra.items()
                        if k not in _NOT_REGIME))


def rate_label(rate: float | None) -> str:
    return "free" if rate is None else f"{rate:g} units/s"


def _sort_key(v: float | None) -> tuple[int, float]:
    return (0, 0.0) if v is None else (1, float(v))


def ablation_label(row: Row) -> str:
    """The ablation a run belongs to: its ``ablation`` label, else, if it
    exempts object types from focus without a label, one made of them, so
    that such runs are never pooled with the un-ablated ones ("" for those).

    >>> ablation_label({"ablation": "no-items", "focus_exempt": ["item"]})
    'no-items'
    >>> ablation_label({"ablation": "", "focus_exempt": ["robot", "item"]})
    'exempt item+robot'
    >>> ablation_label({"ablation": "", "focus_exempt": []})
    ''
    """
    label = str(row.get("ablation") or "")
    exempt = row.get("focus_exempt") or ()
    if label or not isinstance(exempt, list | tuple) or not exempt:
        return label
    return "exempt " + "+".join(sorted(str(t) for t in exempt))


def settings(rows: Iterable[Row], *, ablation: str | None = "") -> list[Setting]:
    """The settings present, ``(ablation, compute_rate, strength)`` of the focus-on runs.

    Each setting's focus-off runs are those of the same ablation and compute
    rate with the same strength if any are stored, else those with no
    strength, else all of that rate (one per seed, team size and trace). An
    ablation run only with focus on is compared with the plain focus-off runs:
    with focus off every object is local, so exempting types changes nothing.
    With ``ablation=None`` every label is included. Runs of different
    regimes (:func:`regime_of`) are kept apart: one setting per regime.
    """
    rows = list(rows)
    out = []
    by_regime: dict[tuple[tuple[str, str], ...], list[Row]] = {}
    for r in rows:
        by_regime.setdefault(regime_of(r), []).append(r)
    for regime in sorted(by_regime):
        out += [dataclasses.replace(s, regime=regime)
                for s in _settings(by_regime[regime], ablation)]
    return out


def _settings(rows: Sequence[Row], ablation: str | None) -> list[Setting]:
    """:func:`settings` within one regime."""
    keys: set[tuple[str, float | None, float | None]] = set()
    for r in rows:
        if ablation is not None and ablation_label(r) != ablation:
            continue
        lab = ablation_label(r)
        if r["focus"] == "on":
            keys.add((lab, r.get("compute_rate"), r.get("strength")))
    off_keys = {(ablation_label(r), r.get("compute_rate")) for r in rows
                if r["focus"] == "off" and (ablation is None
                                            or ablation_label(r) == ablation)}
    for lab, rate in off_keys:
        if not any(k[0] == lab and k[1] == rate for k in keys):
            keys.add((lab, rate, None))
    out = []
    for lab, rate, strength in sorted(keys, key=lambda k: (k[0], _sort_key(k[1]),
                                                            _sort_key(k[2]))):
        on = tuple(r for r in rows if r["focus"] == "on" and ablation_label(r) == lab
                   and r.get("compute_rate") == rate and r.get("strength") == strength)
        off_all = [r for r in rows if r["focus"] == "off" and ablation_label(r) == lab
                   and r.get("compute_rate") == rate]
        if not off_all and lab:
            # Focus off makes every object local: exempting types from focus
            # changes nothing there, so an ablation's off runs are the plain ones.
            off_all = [r for r in rows if r["focus"] == "off" and not ablation_label(r)
                       and r.get("compute_rate") == rate]
        off = [r for r in off_all if r.get("strength") == strength and strength is not None]
        if not off:
            off = [r for r in off_all if r.get("strength") is None]
        if not off:
            seen: set[tuple[int, int, str]] = set()
            for r in off_all:
                key = (int(r["robots"]), int(r["seed"]), str(r.get("trace_sha256")))
                if key not in seen:
                    seen.add(key)
                    off.append(r)
        out.append(Setting(lab, rate, strength, on, tuple(off)))
    return out


# --------------------------------------------------------------------------- formatting

def _f(x: float | None, nd: int = 1) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    return f"{x:.{nd}f}"


def _p(p: float) -> str:
    return "<0.0001" if p < 1e-4 else f"{p:.4f}"


def _ci(m: float, lo: float, hi: float, nd: int = 1) -> str:
    if math.isnan(lo):
        return _f(m, nd)
    return f"{_f(m, nd)} [{_f(lo, nd)}, {_f(hi, nd)}]"


def _median(t: np.ndarray[Any, Any], e: np.ndarray[Any, Any], tau: float) -> str:
    m = stats.km_median(t, e)
    return f"> {tau:g}" if m is None else _f(m)


def _table(header: Sequence[str], body: Iterable[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in body]
    return [*lines, ""]


def _verdict(ok: bool) -> str:
    return "**REPRODUCED**" if ok else "**NOT REPRODUCED**"


# --------------------------------------------------------------------------- tables

def _time_table(setting: Setting, field: str, tau: float) -> list[str]:
    body = []
    for focus, rows in (("on", setting.on), ("off", setting.off)):
        for size, rs in by_size(rows).items():
            t, e = times(rs, field)
            rm = stats.km_restricted_mean(t, e, tau=tau)
            body.append([str(size), focus, str(len(rs)), str(int((~e).sum())),
                         _f(float(np.mean(np.minimum(t, tau)))), _median(t, e, tau),
                         _ci(rm.estimate, *stats.rm_interval_in_support(rm))])
    body.sort(key=lambda b: (int(b[0]), b[1]))
    # The interval is the figures' (logit of mean / limit), so it stays in [0, limit].
    return _table(["robots", "focus", "n", "censored", "mean, censored at limit",
                   "KM median", "KM restricted mean [95% CI within 0..limit]"], body)


def _switch_table(setting: Setting) -> list[str]:
    body = []
    for focus, rows in (("on", setting.on), ("off", setting.off)):
        for size, rs in by_size(rows).items():
            v = [switches_per_robot_minute(r) for r in rs]
            body.append([str(size), focus, str(len(rs)), _ci(*stats.mean_ci(v), nd=2)])
    body.sort(key=lambda b: (int(b[0]), b[1]))
    return _table(["robots", "focus", "n", "switches per robot-minute [95% CI]"], body)


# --------------------------------------------------------------------------- claims

@dataclass(frozen=True)
class Claim:
    """One claim's verdict and the Markdown lines with its numbers."""

    number: int
    title: str
    reproduced: bool
    lines: tuple[str, ...]


def _advantage(on: Sequence[Row], off: Sequence[Row], field: str, tau: float
               ) -> dict[int, tuple[float, float]]:
    """Per team size: restricted mean off minus on (s; > 0 focus faster) and its variance."""
    on_s, off_s = by_size(on), by_size(off)
    out = {}
    for size in sorted(set(on_s) & set(off_s)):
        a = stats.km_restricted_mean(*times(on_s[size], field), tau=tau)
        b = stats.km_restricted_mean(*times(off_s[size], field), tau=tau)
        var = sum(0.0 if math.isnan(x.se) else x.se ** 2 for x in (a, b))
        out[size] = (b.estimate - a.estimate, var)
    return out


def paired_differences(on: Sequence[Row], off: Sequence[Row], field: str, tau: float
                       ) -> dict[int, dict[int, float]]:
    """Per team size, per seed with both runs: ``min(T_off, tau) - min(T_on, tau)``
    (s; > 0 focus faster). A focus-on and a focus-off run of one seed share the
    arena, the layout and the start, so their difference removes the seed's luck.

    >>> on = [{"robots": 2, "seed": 1, "completion_s": 50.0}, {"robots": 2, "seed": 2,
    ...        "completion_s": None}]
    >>> off = [{"robots": 2, "seed": 1, "completion_s": 80.0}, {"robots": 2, "seed": 2,
    ...         "completion_s": 90.0}, {"robots": 2, "seed": 3, "completion_s": 70.0}]
    >>> paired_differences(on, off, "completion_s", tau=100.0)  # seed 2 on: censored at 100
    {2: {1: 30.0, 2: -10.0}}
    """
    def restricted(rows: Sequence[Row]) -> dict[tuple[int, int], float]:
        out = {}
        for r in rows:
            v = r.get(field)
            out[(int(r["robots"]), int(r["seed"]))] = tau if v is None else min(float(v), tau)
        return out

    a, b = restricted(on), restricted(off)
    res: dict[int, dict[int, float]] = {}
    for key in sorted(set(a) & set(b)):
        res.setdefault(key[0], {})[key[1]] = b[key] - a[key]
    return res


def _paired_claim1(s: Setting, tau: float, alpha: float) -> list[str]:
    d = paired_differences(s.on, s.off, FIRST, tau)
    if not d:
        return []
    sizes = sorted(d)
    tests = [stats.signed_rank_test(list(d[k].values()), alternative="greater") for k in sizes]
    adjusted = stats.holm([t.p_value for t in tests])
    pooled = stats.signed_rank_test([v for k in sizes for v in d[k].values()],
                                    strata=[k for k in sizes for _ in d[k]],
                                    alternative="greater")
    n_rej = sum(p < alpha for p in adjusted)
    cells = []
    for k, t, padj in zip(sizes, tests, adjusted, strict=True):
        m, lo, hi = stats.mean_ci(list(d[k].values()))
        cells.append(f"{k}: {_ci(m, lo, hi)} (n={len(d[k])}, p={_p(t.p_value)}, "
                     f"Holm {_p(padj)})")
    holds = pooled.p_value < alpha and n_rej > len(sizes) / 2
    return ["", "Secondary, paired by seed (declared in advance; never changes the verdict): "
            "mean paired difference off − on of min(T, τ) with its t 95% interval and the "
            "exact one-sided signed-rank test per size — " + "; ".join(cells) + ". Pooled "
            f"stratified signed-rank test: p = {_p(pooled.p_value)}; Holm-adjusted per-size "
            f"tests reject at {n_rej} of {len(sizes)} sizes; holds (paired): "
            f"{'yes' if holds else 'no'}."]


def _paired_claim2(s: Setting, tau: float, alpha: float) -> list[str]:
    d = paired_differences(s.on, s.off, FIRST, tau)
    sizes = [k for k in sorted(d) if len(d[k]) >= 2]
    if len(sizes) < 3:
        return []
    means = [float(np.mean(list(d[k].values()))) for k in sizes]
    var = [float(np.var(list(d[k].values()), ddof=1)) / len(d[k]) for k in sizes]
    r = stats.contrast_trend(sizes, means, var, alternative="greater")
    return ["", "Secondary, paired by seed (never changes the verdict): linear-trend "
            f"contrast of the per-size mean paired differences: slope = {_f(r.slope, 2)} s per "
            f"robot (SE {_f(r.se, 2)}), p one-sided = {_p(r.p_value)}."]


def _claim1(s: Setting, tau: float, alpha: float) -> Claim:
    title = "Focus on brings the first item home sooner than focus off"
    on_s, off_s = by_size(s.on), by_size(s.off)
    sizes = sorted(set(on_s) & set(off_s))
    if not sizes:
        return Claim(1, title, False, ("Not testable: no team size has runs with focus on "
                                       "and with focus off.",))
    tests = [stats.gehan_test(*times(on_s[k], FIRST), *times(off_s[k], FIRST),
                              alternative="less") for k in sizes]
    adjusted = stats.holm([t.p_value for t in tests])
    adv = _advantage(s.on, s.off, FIRST, tau)
    body = []
    for k, t, padj in zip(sizes, tests, adjusted, strict=True):
        ton, eon = times(on_s[k], FIRST)
        toff, eoff = times(off_s[k], FIRST)
        body.append([str(k), f"{t.n[0]}/{t.n[1]}", _median(ton, eon, tau),
                     _median(toff, eoff, tau), _f(adv[k][0]), _f(t.z, 2), _p(t.p_value),
                     _p(padj), "yes" if padj < alpha else "no"])
    on_t, on_e = times(s.on, FIRST)
    off_t, off_e = times(s.off, FIRST)
    pooled = stats.gehan_test(
        on_t, on_e, off_t, off_e, alternative="less",
        x_strata=[int(r["robots"]) for r in s.on], y_strata=[int(r["robots"]) for r in s.off])
    n_rej = sum(p < alpha for p in adjusted)
    ok = pooled.p_value < alpha and n_rej > len(sizes) / 2
    lines = _table(["robots", "n on/off", "KM median on (s)", "KM median off (s)",
                    "advantage off−on (s, KM restricted mean)", "z", "p one-sided",
                    "p Holm", f"rejects at α={alpha:g}"], body)
    lines.append(f"Pooled stratified Gehan test (strata: team size): z = {_f(pooled.z, 2)}, "
                 f"p = {_p(pooled.p_value)}; Holm-adjusted per-size tests reject at "
                 f"{n_rej} of {len(sizes)} team sizes (rule: pooled p < {alpha:g} and more "
                 "than half of the sizes).")
    lines += _paired_claim1(s, tau, alpha)
    return Claim(1, title, ok, tuple(lines))


def _claim2(s: Setting, tau: float, alpha: float) -> Claim:
    title = "The focus advantage (first item home) grows with team size"
    adv = _advantage(s.on, s.off, FIRST, tau)
    if len(adv) < 3:
        return Claim(2, title, False, (f"Not testable: {len(adv)} team size(s) with both "
                                       "conditions; the trend needs at least 3.",))
    sizes = list(adv)
    d = [adv[k][0] for k in sizes]
    r = stats.contrast_trend(sizes, d, [adv[k][1] for k in sizes], alternative="greater")
    at_max = float(np.mean(d)) + r.slope * (max(sizes) - float(np.mean(sizes)))
    ok = r.p_value < alpha and at_max > 0
    lines = ("Per-size advantage (KM restricted mean off − on, s): "
             + ", ".join(f"{k}: {_f(v)}" for k, v in zip(sizes, d, strict=True)) + ".",
             "",
             f"Linear-trend contrast: slope = {_f(r.slope, 2)} s per robot "
             f"(SE {_f(r.se, 2)}), z = {_f(r.z, 2)}, p one-sided = {_p(r.p_value)}; fitted "
             f"advantage at {max(sizes)} robots = {_f(at_max)} s; Spearman ρ (descriptive) = "
             f"{_f(r.spearman, 2)}. Rule: p < {alpha:g} and fitted advantage at the largest "
             "team > 0.", *_paired_claim2(s, tau, alpha))
    return Claim(2, title, ok, lines)


def _claim3(s: Setting, tau: float, alpha: float) -> Claim:
    title = "Mission completion time falls as the team grows (focus on)"
    lines = []
    ok = False
    for focus, rows in (("on", s.on), ("off", s.off)):
        if len(by_size(rows)) < 2:
            lines.append(f"Focus {focus}: not testable (fewer than 2 team sizes).")
            continue
        t, e = times(rows, COMPLETION)
        r = stats.trend_test([int(x["robots"]) for x in rows], t, e, alternative="less")
        role = "the claim's test" if focus == "on" else "secondary, not part of the verdict"
        lines.append(f"Focus {focus} ({role}): censored trend test z = {_f(r.z, 2)}, "
                     f"p one-sided = {_p(r.p_value)}, {int((~e).sum())} of {len(rows)} "
                     "runs censored.")
        if focus == "on":
            ok = r.p_value < alpha
    lines.append(f"\nRule: focus-on p < {alpha:g}.")
    return Claim(3, title, ok, tuple(lines))


def _claim4(s: Setting, tau: float, alpha: float) -> Claim:
    title = "Even-sized teams complete faster than odd-sized ones (focus on)"
    lines = []
    ok = False
    for focus, rows in (("on", s.on), ("off", s.off)):
        sizes = list(by_size(rows))
        n_even = sum(k % 2 == 0 for k in sizes)
        if n_even < 2 or len(sizes) - n_even < 2:
            lines.append(f"Focus {focus}: not testable (needs at least 2 even and 2 odd "
                         "team sizes).")
            continue
        t, e = times(rows, COMPLETION)
        r = stats.parity_test([int(x["robots"]) for x in rows], t, e, tau=tau)
        role = "the claim's test" if focus == "on" else "secondary, not part of the verdict"
        fit = ", ".join(f"{k}: {_f(lv)}→{_f(ft)}"
                        for k, lv, ft in zip(r.sizes, r.level, r.fit, strict=True))
        lines.append(f"Focus {focus} ({role}): monotone fit (KM restricted mean → fit, s) "
                     f"{fit}; mean residual even {_f(r.mean_residual_even)} s, odd "
                     f"{_f(r.mean_residual_odd)} s; Gehan test on residuals (even lower) "
                     f"z = {_f(r.test.z, 2)}, p one-sided = {_p(r.test.p_value)}.")
        if focus == "on":
            ok = r.test.p_value < alpha
    lines.append(f"\nRule: focus-on p < {alpha:g}.")
    return Claim(4, title, ok, tuple(lines))


def claims(setting: Setting, *, alpha: float = 0.05) -> list[Claim]:
    """The four claims of section 4.5 evaluated on one setting's runs."""
    rows = list(setting.on) + list(setting.off)
    if not rows:
        raise ValueError("a setting with no runs")
    tau = tau_of(rows)
    return [f(setting, tau, alpha) for f in (_claim1, _claim2, _claim3, _claim4)]


# --------------------------------------------------------------------------- map and ablations

def _map_section(rows: Sequence[Row], alpha: float, h: str) -> list[str]:
    sets = [s for s in settings(rows) if s.on and s.off]
    if not sets:
        return []
    regimes = any(s.regime for s in sets)
    out = [f"{h}# Focus advantage map", "",
           "Cell: KM restricted mean off − on (s; positive = focus faster), with **helps** / "
           "**hurts** where Gehan's one-sided test in that direction rejects after Holm "
           f"across all cells of the map (α = {alpha:g}); · = no detectable difference. A few "
           "censored runs weigh heavily in a mean and only once in a rank test, so the sign of "
           "the number and the test's verdict can disagree.", ""]
    summary = []
    for field in (COMPLETION, FIRST):
        cells: list[tuple[Setting, int, float, float, float]] = []
        for s in sets:
            tau = tau_of(list(s.on) + list(s.off))
            on_s, off_s = by_size(s.on), by_size(s.off)
            adv = _advantage(s.on, s.off, field, tau)
            for k in adv:
                a, b = times(on_s[k], field), times(off_s[k], field)
                helps = stats.gehan_test(*a, *b, alternative="less").p_value
                hurts = stats.gehan_test(*a, *b, alternative="greater").p_value
                cells.append((s, k, adv[k][0], helps, hurts))
        sizes = sorted({c[1] for c in cells})
        body, verdicts = _map_rows(sets, cells, sizes, alpha, regimes, _f)
        out.append(f"{h}## {MEASURES[field].capitalize()}")
        out.append("")
        out += _table(_setting_header(regimes) + [f"{k} robots" for k in sizes], body)
        for label, v in verdicts.items():
            parts = []
            if v.get("helps"):
                parts.append(f"focus helps at {_sizes(v['helps'])} robots")
            if v.get("hurts"):
                parts.append(f"focus hurts at {_sizes(v['hurts'])} robots")
            if not parts:
                parts.append("no detectable difference at any team size")
            elif v.get("·"):
                parts.append(f"no detectable difference at {_sizes(v['·'])}")
            summary.append(f"- {MEASURES[field].capitalize()}, {label}: " + "; ".join(parts)
                           + ".")
    return [*out, "Where focus helps and where it hurts, in plain words:", "", *summary, "",
            *_paired_map(sets, alpha, h)]


#: One cell of a map: its setting, team size, value, and the p-values of
#: "focus helps" and "focus hurts" before Holm.
_Cell: TypeAlias = tuple[Setting, int, Any, float, float]


def _map_rows(sets: Sequence[Setting], cells: Sequence[_Cell], sizes: Sequence[int],
              alpha: float, regimes: bool, fmt: Callable[[Any], str]
              ) -> tuple[list[list[str]], dict[str, dict[str, list[int]]]]:
    """A map's table rows (a setting per row, a size per column: the value
    and **helps** / **hurts** after Holm across all cells) and, by setting
    label, the sizes of each verdict."""
    h_adj = stats.holm([c[3] for c in cells])
    x_adj = stats.holm([c[4] for c in cells])
    body = []
    verdicts: dict[str, dict[str, list[int]]] = {}
    for s in sets:
        row = _setting_cells(s, regimes)
        for k in sizes:
            hit = [(c, ha, xa) for c, ha, xa in zip(cells, h_adj, x_adj, strict=True)
                   if c[0] is s and c[1] == k]
            if not hit:
                row.append("")
                continue
            c, ha, xa = hit[0]
            tag = "helps" if ha < alpha else "hurts" if xa < alpha else "·"
            row.append(f"{fmt(c[2])} {'**' + tag + '**' if tag != '·' else tag}")
            verdicts.setdefault(s.label, {}).setdefault(tag, []).append(k)
        body.append(row)
    return body, verdicts


def _paired_map(sets: Sequence[Setting], alpha: float, h: str) -> list[str]:
    """The secondary map: per cell the mean paired difference (seeds with both
    runs) with its t interval, and the exact signed-rank tests (helps, hurts),
    Holm across all cells."""
    regimes = any(s.regime for s in sets)
    out = [f"{h}## Paired by seed (secondary, declared in advance)", "",
           "Cell: mean over seeds of min(T_off, τ) − min(T_on, τ) (s) with its t 95% interval; "
           "**helps** / **hurts** where the exact one-sided signed-rank test rejects after "
           f"Holm across all cells (α = {alpha:g}). Never changes a verdict above.", ""]
    for field in (COMPLETION, FIRST):
        cells = []
        for s in sets:
            d = paired_differences(s.on, s.off, field, tau_of(list(s.on) + list(s.off)))
            for k in sorted(d):
                v = list(d[k].values())
                cells.append((s, k, stats.mean_ci(v) if len(v) > 1 else (v[0],) * 3,
                              stats.signed_rank_test(v, alternative="greater").p_value,
                              stats.signed_rank_test(v, alternative="less").p_value))
        if not cells:
            continue
        sizes = sorted({c[1] for c in cells})
        body, _ = _map_rows(sets, cells, sizes, alpha, regimes, lambda v: _ci(*v))
        out += [f"{h}### {MEASURES[field].capitalize()}, paired", ""]
        out += _table(_setting_header(regimes) + [f"{k} robots" for k in sizes], body)
    return out


def _setting_header(regimes: bool) -> list[str]:
    return ["compute rate", "strength"] + (["regime"] if regimes else [])


def _setting_cells(s: Setting, regimes: bool) -> list[str]:
    cells = [rate_label(s.compute_rate), "—" if s.strength is None else f"{s.strength:g}"]
    if regimes:
        cells.append(", ".join(f"{k}={v}" for k, v in s.regime) or "—")
    return cells


def _sizes(ks: Sequence[int]) -> str:
    return ", ".join(str(k) for k in ks)


def _mean_advantage(s: Setting, field: str, sizes: Sequence[int]) -> tuple[float, float]:
    tau = tau_of(list(s.on) + list(s.off))
    adv = _advantage(s.on, s.off, field, tau)
    return _over_sizes(adv, sizes)


def _over_sizes(per_size: Mapping[int, tuple[float, float]], sizes: Sequence[int]
                ) -> tuple[float, float]:
    """The mean over ``sizes`` of per-size (estimate, variance) pairs and its
    standard error (the sizes' runs are independent); nan when none is there."""
    d = [per_size[k] for k in sizes if k in per_size]
    if not d:
        return math.nan, math.nan
    return (float(np.mean([x for x, _ in d])), math.sqrt(sum(v for _, v in d)) / len(d))


def _contribution(ablated: Setting, base: Setting, field: str,
                  sizes: Sequence[int]) -> tuple[float, float]:
    """A mechanism's contribution over ``sizes``: the advantage with it
    (``base``, no ablation) minus the advantage without it (``ablated``), and
    its standard error.

    Both advantages subtract focus-off outcomes that are the same (with focus
    off every object is local, so exempting a type changes nothing), so they
    cancel: the contribution is the restricted mean of the ablated focus-on
    runs minus that of the un-ablated ones, and its variance is theirs alone.
    (Taking the difference of the two advantages' intervals, as the report
    once did, counted the shared focus-off runs' variance twice.) Unpaired:
    the seeds' shared layouts are not used.

    >>> def run(seed, done, **kw):
    ...     return {"robots": 4, "seed": seed, "completion_s": done, "timed_out": False,
    ...             "time_limit_s": 100.0, **kw}
    >>> off = tuple(run(s, t) for s, t in ((1, 45.0), (2, 55.0)))
    >>> base = Setting("", None, 1.0, (run(1, 20.0), run(2, 30.0)), off)
    >>> ablated = Setting("exempt-item", None, 1.0, (run(1, 40.0), run(2, 60.0)), off)
    >>> c, se = _contribution(ablated, base, "completion_s", [4])
    >>> c  # (50 - 25) - (50 - 50)
    25.0
    >>> rm = [stats.km_restricted_mean(*times(g.on, "completion_s"), tau=100.0)
    ...       for g in (base, ablated)]
    >>> math.isclose(se ** 2, rm[0].se ** 2 + rm[1].se ** 2)  # the focus-on groups' alone
    True
    """
    tau = tau_of([*ablated.on, *ablated.off, *base.on, *base.off])
    # _advantage(on, off) is RM(off) - RM(on): here RM(ablated on) - RM(base on).
    return _over_sizes(_advantage(base.on, ablated.on, field, tau), sizes)


def _paired_contribution(ablated: Setting, base: Setting, field: str,
                         sizes: Sequence[int]) -> tuple[float, float, float, float] | None:
    """The contribution paired by seed, when the ablated and the un-ablated
    focus-on runs have the same seeds at every size of ``sizes``: per seed the
    mean over the sizes of ``min(T_ablated, tau) - min(T_base, tau)``; the mean
    of those, its t 95% interval and the two-sided exact signed-rank p. None
    when the seeds differ (then the unpaired interval is used).

    >>> def run(seed, done):
    ...     return {"robots": 4, "seed": seed, "completion_s": done, "timed_out": False,
    ...             "time_limit_s": 100.0}
    >>> base = Setting("", None, 1.0, (run(1, 20.0), run(2, 30.0), run(3, 25.0)), ())
    >>> abl = Setting("exempt-item", None, 1.0, (run(1, 40.0), run(2, 45.0), run(3, 50.0)), ())
    >>> m, lo, hi, p = _paired_contribution(abl, base, "completion_s", [4])
    >>> m, round(lo, 1), round(hi, 1), p        # differences 20, 15, 25; 3 pairs: p >= 1/4
    (20.0, 7.6, 32.4, 0.25)
    """
    tau = tau_of([*ablated.on, *base.on])
    d = paired_differences(base.on, ablated.on, field, tau)  # ablated - base, per seed
    if not sizes or any(k not in d for k in sizes):
        return None
    seeds = set(d[sizes[0]])
    for k in sizes:
        want = {int(r["seed"]) for r in ablated.on if int(r["robots"]) == k}
        have = {int(r["seed"]) for r in base.on if int(r["robots"]) == k}
        if want != have or set(d[k]) != seeds:
            return None
    per_seed = [float(np.mean([d[k][sd] for k in sizes])) for sd in sorted(seeds)]
    if len(per_seed) < 2:
        return None
    m, lo, hi = stats.mean_ci(per_seed)
    return m, lo, hi, stats.signed_rank_test(per_seed, alternative="two-sided").p_value


def _ablation_section(rows: Sequence[Row], h: str) -> list[str]:
    labels = sorted({ablation_label(r) for r in rows} - {""})
    if not labels:
        return []
    base = {(s.compute_rate, s.strength, s.regime): s for s in settings(rows) if s.on and s.off}
    out = [f"{h}# Ablations", "",
           "Each label switches one mechanism off (exempting its object type from focus; "
           "with focus off every object is local already, so the plain focus-off runs are "
           "the comparison); both sides use the ablated runs' seeds only. Advantage: KM "
           "restricted mean off − on, averaged over the team sizes both runs share (s, "
           "positive = focus faster). Contribution of the mechanism = advantage with it "
           "(no ablation) − advantage without it, which is the ablated focus-on runs' "
           "restricted mean − the un-ablated ones' (the focus-off outcomes cancel). Where "
           "both have the same seeds at every shared size it is paired by seed (per seed, "
           "the mean over sizes of the ablated minus the un-ablated run's min(T, τ); t 95% "
           "interval over seeds, exact two-sided signed-rank p); otherwise unpaired (normal "
           "interval from the restricted means' variances). Advantage intervals: normal, "
           "from the restricted means' variances.", ""]
    body = []
    for lab in labels:
        for s in settings(rows, ablation=lab):
            if not (s.on and s.off):
                continue
            b = base.get((s.compute_rate, s.strength, s.regime))
            if b is not None:  # the same seeds on both sides: the seeds' luck cancels
                seeds = {r["seed"] for r in s.on}
                b = dataclasses.replace(b, on=tuple(r for r in b.on if r["seed"] in seeds),
                                        off=tuple(r for r in b.off if r["seed"] in seeds))
            seeds_off = {r["seed"] for r in s.on}
            s = dataclasses.replace(s, off=tuple(r for r in s.off if r["seed"] in seeds_off))
            shared = sorted(set(by_size(s.on)) & set(by_size(s.off)))
            if b is not None:
                shared = [k for k in shared if k in by_size(b.on) and k in by_size(b.off)]
            row = [lab + "".join(f", {k}={v}" for k, v in s.regime), rate_label(s.compute_rate),
                   "—" if s.strength is None else f"{s.strength:g}", _sizes(shared)]
            for field in (COMPLETION, FIRST):
                a, ase = _mean_advantage(s, field, shared)
                row.append(_ci(a, a - 1.96 * ase, a + 1.96 * ase))
                if b is None:
                    row.append("no un-ablated runs")
                    continue
                pc = _paired_contribution(s, b, field, shared)
                if pc is not None:
                    row.append(f"{_ci(*pc[:3])} paired, p = {_p(pc[3])}")
                else:
                    c, cse = _contribution(s, b, field, shared)
                    row.append(f"{_ci(c, c - 1.96 * cse, c + 1.96 * cse)} unpaired")
            body.append(row)
    return out + _table(["ablation", "compute rate", "strength", "team sizes",
                         "advantage, completion (s)", "contribution, completion (s)",
                         "advantage, first home (s)", "contribution, first home (s)"], body)


# --------------------------------------------------------------------------- report

def _group_report(rows: Sequence[Row], alpha: float, level: int) -> list[str]:
    h = "#" * level
    scen = sorted({str(r["scenario"]) for r in rows})
    sizes = sorted({int(r["robots"]) for r in rows})
    seeds = sorted({int(r["seed"]) for r in rows})
    out = [f"{h} Results: content {rows[0]['content_hash']}, code {rows[0]['code_hash']}", "",
           f"Scenario(s): {', '.join(scen)}; {len(rows)} runs; team sizes {_sizes(sizes)}; "
           f"{len(seeds)} seeds; time limit(s) "
           f"{', '.join(f'{v:g}' for v in sorted({float(r['time_limit_s']) for r in rows}))} s.",
           ""]
    base = settings(rows)
    if not base:
        out += ["No un-ablated runs (ablation label \"\"): the claims are evaluated only on "
                "un-ablated runs.", ""]
    verdicts = []
    for s in base:
        tau = tau_of(list(s.on) + list(s.off))
        out += [f"{h}# Setting: {s.label}", "",
                f"Censored runs count at the limit in the plain mean (a lower bound of the true "
                f"mean); the Kaplan-Meier restricted mean estimates E[min(T, {tau:g} s)] and is "
                "what the figures show. When every censored run stopped at the limit the two "
                "coincide.", ""]
        out += [f"{h}## Fig. 6 table: time to first item home (s)", ""]
        out += _time_table(s, FIRST, tau)
        out += [f"{h}## Fig. 7 table: mission completion time (s)", ""]
        out += _time_table(s, COMPLETION, tau)
        out += [f"{h}## Behaviour switches per robot-minute", ""]
        out += _switch_table(s)
        out += [f"{h}## The paper's claims (tests fixed in advance, α = {alpha:g})", ""]
        for c in claims(s, alpha=alpha):
            out += [f"**Claim {c.number}: {c.title}** — {_verdict(c.reproduced)}", ""]
            out += [*list(c.lines), ""]
            verdicts.append((s.label, c))
    if len(base) > 1:
        out += [f"{h}# Claims over all settings", ""]
        out += _table(["setting"] + [f"claim {i}" for i in range(1, 5)],
                      [[lab] + ["REPRODUCED" if c.reproduced else "NOT REPRODUCED"
                                for c in [c for lb, c in verdicts if lb == lab]]
                       for lab in dict.fromkeys(lb for lb, _ in verdicts)])
    out += _map_section(rows, alpha, h) + _ablation_section(rows, h)
    return out


def verdict_table(rows: Iterable[Row], *, alpha: float = 0.05) -> list[str]:
    """The verdict of each claim in each regime: one Markdown row per group
    ``(content_hash, code_hash)`` and un-ablated setting with both conditions
    (compute rate, strength, other overrides), the paired secondary test of
    claim 1 beside; [] when there is only one such setting (its claims
    section says it all).

    >>> from mapfocus.testing import synthetic_rows
    >>> rows = synthetic_rows(seed=1, seeds=4, sizes=[2, 4, 6], compute_rates=[None, 5.0])
    >>> print("\\n".join(verdict_table(rows)[2:4]))
    | group | setting | runs | claim 1 | claim 2 | claim 3 | claim 4 | claim 1, paired (secondary) |
    |---|---|---|---|---|---|---|---|
    """
    body = []
    groups = group_rows(rows)
    for i, g in enumerate(groups.values(), 1):
        for s in settings(g):
            if not (s.on and s.off):
                continue
            cs = claims(s, alpha=alpha)
            paired = next((ln for c in cs if c.number == 1 for ln in c.lines
                           if "holds (paired): " in ln), "")
            held = paired.rpartition("holds (paired): ")[2].rstrip(".") or "—"
            code = str(g[0]["code_hash"])[:10]
            body.append([f"{i} (code {code})", s.label, str(len(s.on) + len(s.off)),
                         *["REPRODUCED" if c.reproduced else "not reproduced" for c in cs],
                         held])
    if len(body) < 2:
        return []
    return ["## Verdicts by regime", "",
            *_table(["group", "setting", "runs", "claim 1", "claim 2", "claim 3", "claim 4",
                     "claim 1, paired (secondary)"], body),
            "", "Each verdict is its regime's pre-registered test alone (docs/experiments.md); "
            "a regime that reproduces a claim says nothing of the others.", ""]


def report(rows: Iterable[Row], *, alpha: float = 0.05, content_hash: str | None = None,
           code_hash: str | None = None) -> str:
    """The Markdown report of ``rows`` (one flat dict per run).

    Rows of different ``(content_hash, code_hash)`` are never pooled: each group
    is reported in its own section, or pass ``content_hash`` (a prefix is
    enough) and/or ``code_hash`` to report one.
    """
    rows = [r for r in rows
            if (content_hash is None or str(r["content_hash"]).startswith(content_hash))
            and (code_hash is None or str(r["code_hash"]).startswith(code_hash))]
    if not rows:
        raise ValueError("no runs to report" + (" for the selected hashes"
                                                if content_hash or code_hash else ""))
    groups = group_rows(rows)
    out = ["# Map Focus experiments: report", "",
           f"Tests, directions and rules fixed in advance in docs/experiments.md; α = {alpha:g}, "
           "one-sided, Holm across team sizes. Runs that hit the time limit are right-censored "
           "at it, never dropped.", ""]
    out += verdict_table(rows, alpha=alpha)
    if len(groups) > 1:
        out += [f"**These rows come from {len(groups)} different (content hash, code hash) "
                "groups. Results of different scenario/rule/behaviour files or of different "
                "code are never mixed: each group is reported separately below.**", ""]
        for i, g in enumerate(groups.values(), 1):
            out += [f"## Group {i} of {len(groups)}", "", *_group_report(g, alpha, 3)]
    else:
        out += _group_report(rows, alpha, 2)
    return "\n".join(out).rstrip() + "\n"


def __getattr__(name: str) -> Any:
    # 0.1 kept the synthetic rows here; they are in mapfocus.testing now.
    if name == "synthetic_rows":
        import warnings

        from mapfocus import testing

        warnings.warn("mapfocus.experiments.report.synthetic_rows is deprecated since 0.2; "
                      "import mapfocus.testing.synthetic_rows", DeprecationWarning, stacklevel=2)
        return testing.synthetic_rows
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
