"""Statistics for the experiments of section 4.5: censored times, rank tests, Holm.

Every function takes its data first and its options as keyword arguments, and
works on plain sequences (converted to numpy arrays). Times are *right
censored*: a run that hits the time limit before the event (first item home,
mission complete) has ``event = False`` and its time is the limit -- it is
known only that the true time is at least that. Nothing here drops censored
runs.

The building blocks
    * :func:`kaplan_meier`, :func:`km_median`, :func:`km_restricted_mean` -- the
      Kaplan-Meier survival curve, its median and its *restricted mean* up to
      ``tau`` (the area under the curve, with the Klein-Moeschberger variance,
      small-sample corrected so that without censoring it equals the t-based
      interval of the plain mean, see :func:`mean_ci`). The plots and tables
      use the restricted mean: it is the mean of ``min(T, tau)``, which is what
      the data can tell about a mean when some runs are censored at ``tau``.
    * :func:`gehan_scores` -- each run's score ``#(runs surely faster) -
      #(runs surely slower)``; a pair with one censored run is ordered only
      when the censored time is not below the other's event time.
    * :func:`gehan_test` -- Gehan's generalized Wilcoxon test (Mantel's
      permutation variance), stratified when given strata. Without censoring
      it *is* the Mann-Whitney test. Its p-value is exact (below) up to
      :data:`EXACT_MAX_RUNS` runs per stratum.
    * :func:`signed_rank_test` -- Wilcoxon's signed-rank test of paired
      differences (a focus-on and a focus-off run of one seed share the
      layout), stratified when given strata, its p-value exact.
    * :func:`trend_test` -- a linear rank statistic ``sum (x_i - mean x) U_i``
      of the Gehan scores ``U`` against a covariate (team size): a
      Jonckheere/Spearman-type trend test that handles censoring. Without
      censoring its z is ``sqrt(N-1)`` times the Pearson correlation of the
      covariate with the ranks of the times.
    * :func:`isotonic_decreasing`, :func:`parity_test` -- parity (even against
      odd team sizes) tested on residuals from a monotone (non-increasing)
      fit of time against team size, never on raw neighbours.
    * :func:`contrast_trend` -- a one-sided test of a positive linear trend in
      per-size estimates with known variances (the focus advantage growing with
      team size).
    * :func:`holm` -- Holm's step-down adjustment.

Exact p-values
    A rank statistic's permutation distribution is a distribution of sums of
    integers (Gehan scores; doubled mid-ranks), so it is computed exactly by
    dynamic programming over the attainable sums (:func:`subset_sum_counts`,
    :func:`sign_flip_distribution`), stratified tests convolving the
    strata's distributions. Gehan's test is exact when no stratum has more
    than :data:`EXACT_MAX_RUNS` runs, the signed-rank test always; the trend
    test (hundreds of runs) uses the normal approximation. With 3 seeds per
    point the normal approximation gave p-values that no permutation of the
    data can reach (three runs against three: the smallest exact one-sided
    p-value is 1/20 = 0.05).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy as np
import numpy.typing as npt

from mapfocus.extras import require

require("experiments", "scipy")  # a one-line install hint when it is missing

from scipy import stats as _sps  # type: ignore[import-untyped]  # noqa: E402
from scipy.optimize import isotonic_regression as _isotonic  # type: ignore[import-untyped]  # noqa: E402

__all__ = [
    "EXACT_MAX_RUNS",
    "Alternative",
    "ContrastResult",
    "ParityResult",
    "RestrictedMean",
    "TestResult",
    "contrast_trend",
    "gehan_scores",
    "gehan_test",
    "holm",
    "isotonic_decreasing",
    "kaplan_meier",
    "km_median",
    "km_restricted_mean",
    "mean_ci",
    "parity_test",
    "rm_interval_in_support",
    "sign_flip_distribution",
    "signed_rank_test",
    "subset_sum_counts",
    "trend_test",
]

Alternative: TypeAlias = Literal["less", "greater", "two-sided"]

#: Gehan's test is exact when every stratum has at most this many runs (the
#: dynamic programme then takes well under a second); beyond, normal.
EXACT_MAX_RUNS = 100
FloatArray: TypeAlias = npt.NDArray[np.float64]
BoolArray: TypeAlias = npt.NDArray[np.bool_]


def _arrays(times: Sequence[float] | FloatArray,
            events: Sequence[bool] | BoolArray | None) -> tuple[FloatArray, BoolArray]:
    t = np.asarray(times, dtype=np.float64).reshape(-1)
    e = np.ones(t.shape, dtype=np.bool_) if events is None else np.asarray(
        events, dtype=np.bool_).reshape(-1)
    if t.shape != e.shape:
        raise ValueError(f"times and events differ in length ({t.size} != {e.size})")
    if not np.all(np.isfinite(t)):
        raise ValueError("times must be finite (a censored run has its limit as time)")
    return t, e


def _p_value(z: float, alternative: Alternative) -> float:
    if not math.isfinite(z):
        return 1.0
    if alternative == "less":
        p = float(_sps.norm.cdf(z))
    elif alternative == "greater":
        p = float(_sps.norm.sf(z))
    elif alternative == "two-sided":
        p = float(2.0 * _sps.norm.sf(abs(z)))
    else:
        raise ValueError(f"unknown alternative {alternative!r}")
    return min(1.0, max(0.0, p))


# --------------------------------------------------------------------------- Kaplan-Meier

def kaplan_meier(times: Sequence[float] | FloatArray,
                 events: Sequence[bool] | BoolArray | None = None
                 ) -> tuple[FloatArray, FloatArray]:
    """The Kaplan-Meier estimate: distinct event times and the survival just after each.

    ``events[i]`` is False for a run censored at ``times[i]``.

    >>> t, s = kaplan_meier([1, 2, 2, 3, 4], [True, True, False, True, False])
    >>> t.tolist(), [round(float(x), 4) for x in s]
    ([1.0, 2.0, 3.0], [0.8, 0.6, 0.3])
    """
    t, e = _arrays(times, events)
    ev = np.unique(t[e])
    at_risk = np.array([np.count_nonzero(t >= u) for u in ev], dtype=np.float64)
    deaths = np.array([np.count_nonzero((t == u) & e) for u in ev], dtype=np.float64)
    surv = np.cumprod(1.0 - deaths / at_risk).astype(np.float64)
    return ev, surv


def km_median(times: Sequence[float] | FloatArray,
              events: Sequence[bool] | BoolArray | None = None) -> float | None:
    """The Kaplan-Meier median, or None when the curve never falls to 1/2 (too much censoring).

    The median is the first event time where survival is at most 1/2; when it is
    exactly 1/2 up to the next event time, the midpoint of the two (so that
    without censoring this is the usual sample median).

    >>> km_median([3, 1, 2, 4])
    2.5
    >>> km_median([1, 9, 9, 9], [True, False, False, False]) is None
    True
    """
    ev, s = kaplan_meier(times, events)
    below = np.flatnonzero(s <= 0.5 + 1e-12)
    if below.size == 0:
        return None
    k = int(below[0])
    if abs(float(s[k]) - 0.5) <= 1e-12 and k + 1 < ev.size:
        return float((ev[k] + ev[k + 1]) / 2.0)
    return float(ev[k])


@dataclass(frozen=True)
class RestrictedMean:
    """The Kaplan-Meier restricted mean ``E[min(T, tau)]`` with its 95% interval."""

    estimate: float
    se: float
    low: float
    high: float
    n: int
    censored: int
    tau: float


def km_restricted_mean(times: Sequence[float] | FloatArray,
                       events: Sequence[bool] | BoolArray | None = None, *,
                       tau: float, confidence: float = 0.95) -> RestrictedMean:
    """The restricted mean survival time up to ``tau`` and its t-based interval.

    The estimate is the area under the Kaplan-Meier curve on ``[0, tau]``; its
    variance is Klein and Moeschberger's ``sum A_i^2 d_i / (Y_i (Y_i - d_i))``
    over event times ``t_i <= tau`` (``A_i`` the area from ``t_i`` to ``tau``),
    times ``n / (n - 1)``, and the interval uses Student's t with ``n - 1``
    degrees of freedom. Without censoring (and all times ``<= tau``) the
    estimate is the sample mean and the interval is exactly :func:`mean_ci`'s.
    When every run is censored at ``tau`` the estimate is ``tau`` with zero width.

    >>> r = km_restricted_mean([10, 20, 30], tau=60)
    >>> r.estimate, round(r.low, 3), round(r.high, 3)
    (20.0, -4.841, 44.841)
    >>> km_restricted_mean([10, 60, 60], [True, False, False], tau=60).estimate
    43.333333333333336
    """
    t, e = _arrays(times, events)
    n = int(t.size)
    if n == 0:
        raise ValueError("no runs")
    if tau <= 0:
        raise ValueError(f"tau must be positive, not {tau}")
    ev, s = kaplan_meier(np.minimum(t, tau), e & (t <= tau))
    grid = np.concatenate(([0.0], ev, [tau]))
    surv = np.concatenate(([1.0], s))
    widths = np.diff(grid)
    estimate = float(np.sum(surv * widths))
    # A_i: area under S from the i-th event time to tau
    pieces = surv[1:] * widths[1:]
    area_after = np.cumsum(pieces[::-1])[::-1]
    var = 0.0
    tt = np.minimum(t, tau)
    for i, u in enumerate(ev):
        y = float(np.count_nonzero(tt >= u))
        d = float(np.count_nonzero((tt == u) & e & (t <= tau)))
        if y > d:
            var += float(area_after[i]) ** 2 * d / (y * (y - d))
    if n > 1:
        var *= n / (n - 1)
        se = math.sqrt(var)
        q = float(_sps.t.ppf(0.5 + confidence / 2.0, n - 1))
        low, high = estimate - q * se, estimate + q * se
    else:
        se, low, high = math.nan, math.nan, math.nan
    return RestrictedMean(estimate, se, low, high, n, int(np.count_nonzero(~e)), float(tau))


def rm_interval_in_support(rm: RestrictedMean, *,
                           confidence: float = 0.95) -> tuple[float, float]:
    """A restricted mean's interval that stays within ``(0, tau)``.

    ``E[min(T, tau)]`` lies between 0 and ``tau``, but the symmetric t
    interval of :func:`km_restricted_mean` does not know it: three runs of
    10, 20 and 30 s give ``[-4.8, 44.8]``. Here the interval is built on the
    logit of ``estimate / tau`` (the delta method: its standard error is
    ``se / (tau p (1 - p))``, the same t quantile) and mapped back, so both
    ends stay inside the support; it is asymmetric, longer towards the
    middle. An estimate at 0 or at ``tau`` (every run censored) has no width;
    one run has no interval (``nan``).

    >>> r = km_restricted_mean([10, 20, 30], tau=60)
    >>> [round(x, 2) for x in rm_interval_in_support(r)]
    [4.32, 45.79]
    >>> rm_interval_in_support(km_restricted_mean([60, 60], [False, False], tau=60))
    (60.0, 60.0)
    """
    if rm.n < 2 or math.isnan(rm.se):
        return math.nan, math.nan
    p = rm.estimate / rm.tau
    if p <= 0.0 or p >= 1.0 or rm.se == 0.0:
        return rm.estimate, rm.estimate
    q = float(_sps.t.ppf(0.5 + confidence / 2.0, rm.n - 1))
    half = q * rm.se / (rm.tau * p * (1.0 - p))
    logit = math.log(p / (1.0 - p))
    return (rm.tau / (1.0 + math.exp(-(logit - half))),
            rm.tau / (1.0 + math.exp(-(logit + half))))


def mean_ci(values: Sequence[float] | FloatArray, *,
            confidence: float = 0.95) -> tuple[float, float, float]:
    """The mean and its t-based confidence interval ``(mean, low, high)``.

    With one value the interval is ``(nan, nan)``.

    >>> m, lo, hi = mean_ci([10, 20, 30])
    >>> m, round(lo, 3), round(hi, 3)
    (20.0, -4.841, 44.841)
    """
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    if x.size == 0:
        raise ValueError("no values")
    m = float(np.mean(x))
    if x.size < 2:
        return m, math.nan, math.nan
    half = float(_sps.t.ppf(0.5 + confidence / 2.0, x.size - 1)) * float(
        np.std(x, ddof=1)) / math.sqrt(x.size)
    return m, m - half, m + half


# --------------------------------------------------------------------------- rank tests

def gehan_scores(times: Sequence[float] | FloatArray,
                 events: Sequence[bool] | BoolArray | None = None) -> FloatArray:
    """Gehan's scores: for each run, runs surely faster minus runs surely slower.

    Run ``j`` is surely faster than run ``i`` when ``j`` has an event and either
    ``t_j < t_i``, or ``t_j == t_i`` and ``i`` is censored (censoring is taken to
    follow an event at the same time). Two censored runs, or a censored run and
    a later event, are not ordered. The scores sum to 0.

    >>> gehan_scores([1, 2, 3]).tolist()
    [-2.0, 0.0, 2.0]
    >>> gehan_scores([1, 5, 5], [True, False, False]).tolist()
    [-2.0, 1.0, 1.0]
    """
    t, e = _arrays(times, events)
    ti, tj = t[:, None], t[None, :]
    # faster[i, j]: j surely faster than i
    faster = e[None, :] & ((tj < ti) | ((tj == ti) & ~e[:, None]))
    scores: FloatArray = (faster.sum(axis=1) - faster.sum(axis=0)).astype(np.float64)
    return scores


@dataclass(frozen=True)
class TestResult:
    """A rank test: standardized statistic ``z``, raw statistic, one p-value.

    For two-sample tests ``n`` is ``(n_x, n_y)``, ``events`` the observed events
    per sample and ``medians`` the Kaplan-Meier medians (None: not reached).
    """

    __test__ = False  # not a pytest class

    z: float
    statistic: float
    variance: float
    p_value: float
    alternative: Alternative
    n: tuple[int, ...]
    events: tuple[int, ...]
    medians: tuple[float | None, ...]
    #: True when ``p_value`` is from the exact permutation distribution.
    exact: bool = False


def gehan_test(x_times: Sequence[float] | FloatArray, x_events: Sequence[bool] | BoolArray | None,
               y_times: Sequence[float] | FloatArray, y_events: Sequence[bool] | BoolArray | None,
               *, alternative: Alternative = "less",
               x_strata: Sequence[object] | None = None,
               y_strata: Sequence[object] | None = None) -> TestResult:
    """Gehan's generalized Wilcoxon test of ``x`` against ``y`` for right-censored times.

    ``alternative="less"``: ``x`` tends to have *shorter* times than ``y`` (the
    statistic ``W = sum of x's Gehan scores`` is negative). The variance is
    Mantel's permutation variance ``n_x n_y / (N (N - 1)) * sum U_i^2``. With
    strata (e.g. team size) the scores are computed within each stratum and
    ``W`` and its variance are summed over strata (a stratified test: runs are
    only compared with runs of the same stratum). Without censoring this is the
    Mann-Whitney test:

    >>> r = gehan_test([1, 2, 3], None, [4, 5, 6, 7], None)
    >>> r.statistic, r.exact, round(r.p_value, 4)       # 1 of the C(7, 3) = 35 labellings
    (-12.0, True, 0.0286)
    >>> round(float(_sps.mannwhitneyu([1, 2, 3], [4, 5, 6, 7], alternative="less",
    ...       method="exact").pvalue), 4)
    0.0286

    When there is no information (every pair unordered) ``p = 1``.
    """
    xt, xe = _arrays(x_times, x_events)
    yt, ye = _arrays(y_times, y_events)
    if (x_strata is None) != (y_strata is None):
        raise ValueError("give strata for both samples or for neither")
    xs = np.zeros(xt.size, dtype=object) if x_strata is None else np.asarray(x_strata, dtype=object)
    ys = np.zeros(yt.size, dtype=object) if y_strata is None else np.asarray(y_strata, dtype=object)
    if xs.size != xt.size or ys.size != yt.size:
        raise ValueError("strata differ in length from the times")
    w = var = 0.0
    strata: list[tuple[FloatArray, int]] = []  # each stratum's scores and its n_x
    for stratum in sorted(set(xs.tolist()) | set(ys.tolist()), key=repr):
        mx, my = xs == stratum, ys == stratum
        n1, n2 = int(mx.sum()), int(my.sum())
        if n1 == 0 or n2 == 0:
            continue
        u = gehan_scores(np.concatenate((xt[mx], yt[my])), np.concatenate((xe[mx], ye[my])))
        big_n = n1 + n2
        w += float(u[:n1].sum())
        var += n1 * n2 / (big_n * (big_n - 1)) * float(np.sum(u * u))
        strata.append((u, n1))
    z = w / math.sqrt(var) if var > 0 else math.nan
    exact = var > 0 and all(u.size <= EXACT_MAX_RUNS for u, _ in strata)
    if exact:
        dist = _convolve_all([_sum_distribution(u, n1) for u, n1 in strata])
        p = _tail(dist, round(w), alternative)
    else:
        p = _p_value(z, alternative)
    return TestResult(z, w, var, p, alternative,
                      (int(xt.size), int(yt.size)),
                      (int(xe.sum()), int(ye.sum())),
                      (km_median(xt, xe) if xt.size else None,
                       km_median(yt, ye) if yt.size else None), exact)


# --------------------------------------------------------------------------- exact distributions

#: A distribution of an integer statistic: (its smallest value, probabilities of
#: that value and of each following integer).
_Dist: TypeAlias = tuple[int, FloatArray]


def subset_sum_counts(values: Sequence[int] | npt.NDArray[np.int64], k: int) -> dict[int, int]:
    """How many ``k``-subsets of ``values`` (integers, by position) have each sum.

    This is the permutation distribution of a two-sample rank statistic (the
    sum of one sample's scores) up to its total ``C(N, k)``:

    >>> subset_sum_counts([-1, 0, 1], 2)
    {-1: 1, 0: 1, 1: 1}
    >>> sum(subset_sum_counts([-2, 0, 2, -1, 1], 2).values())   # C(5, 2)
    10
    """
    low, probs = _sum_distribution(np.asarray(values, dtype=np.float64), k)
    total = math.comb(len(values), k)
    return {low + i: round(p * total) for i, p in enumerate(probs.tolist()) if p > 0}


def _sum_distribution(scores: FloatArray, k: int) -> _Dist:
    """The distribution of the sum of a uniformly drawn ``k``-subset of ``scores``.

    Dynamic programme over (subset size, sum): ``ways[j, s]`` = the share of
    ``j``-subsets of the scores seen so far that sum to ``low + s``; adding a
    score ``u`` moves every ``j``-subset to ``j + 1`` shifted by ``u``. Shares
    (floats) rather than counts, since ``C(100, 50)`` overflows int64.
    """
    u = np.rint(scores).astype(np.int64)
    if not np.array_equal(u, scores):
        raise ValueError("exact distributions need integer scores")
    low = int(u[u < 0].sum())
    width = int(np.abs(u).sum()) + 1
    ways = np.zeros((k + 1, width))
    ways[0, -low] = 1.0
    for n_seen, v in enumerate(u.tolist()):
        top = min(k, n_seen + 1)
        # j-subsets that take v, in place from the largest j down
        shifted = np.zeros((top, width))
        if v >= 0:
            shifted[:, v:] = ways[:top, :width - v]
        else:
            shifted[:, :width + v] = ways[:top, -v:]
        ways[1:top + 1] += shifted
    counts = ways[k]
    return low, counts / counts.sum()


def sign_flip_distribution(ranks: Sequence[int] | npt.NDArray[np.int64]) -> dict[int, float]:
    """The distribution of ``sum of the ranks whose sign is +`` when every
    sign is + or - with probability 1/2 independently (Wilcoxon's signed-rank
    statistic under the null, for integer -- e.g. doubled mid- -- ranks).

    >>> sign_flip_distribution([1, 2])
    {0: 0.25, 1: 0.25, 2: 0.25, 3: 0.25}
    """
    low, probs = _flip_distribution(np.asarray(ranks, dtype=np.int64))
    return {low + i: float(p) for i, p in enumerate(probs.tolist()) if p > 0}


def _flip_distribution(ranks: npt.NDArray[np.int64]) -> _Dist:
    probs = np.zeros(int(ranks.sum()) + 1)
    probs[0] = 1.0
    for r in ranks.tolist():
        nxt = probs * 0.5
        nxt[r:] += probs[:probs.size - r] * 0.5
        probs = nxt
    return 0, probs


def _convolve_all(dists: Sequence[_Dist]) -> _Dist:
    low, probs = 0, np.ones(1)
    for lo, p in dists:
        low, probs = low + lo, np.convolve(probs, p)
    return low, probs


def _tail(dist: _Dist, observed: int, alternative: Alternative) -> float:
    """P(statistic as extreme as ``observed``): ``less`` P(S <= obs), ``greater``
    P(S >= obs), ``two-sided`` P(|S - E S| >= |obs - E S|)."""
    low, probs = dist
    values = np.arange(low, low + probs.size)
    if alternative == "less":
        p = float(probs[values <= observed].sum())
    elif alternative == "greater":
        p = float(probs[values >= observed].sum())
    elif alternative == "two-sided":
        mean = float(np.sum(values * probs))
        dev = abs(observed - mean)
        p = float(probs[np.abs(values - mean) >= dev - 1e-9].sum())
    else:
        raise ValueError(f"unknown alternative {alternative!r}")
    return min(1.0, max(0.0, p))  # a sum of shares may round just past 1


def signed_rank_test(differences: Sequence[float] | FloatArray, *,
                     alternative: Alternative = "greater",
                     strata: Sequence[object] | None = None) -> TestResult:
    """Wilcoxon's signed-rank test of paired differences, exact.

    ``alternative="greater"``: the differences tend to be positive. Zeros are
    dropped (Wilcoxon's rule); tied ``|d|`` get mid-ranks (doubled, so that
    they are integers: ``statistic`` is the sum of the positive differences'
    ranks, in ranks). The p-value is the exact sign-flip probability; ``z``
    (its standardized value, for reading) uses the null mean and variance.
    With ``strata`` (e.g. team size) ranks are taken within each stratum and
    the statistics summed, the null distribution being the convolution of
    the strata's. Differences equal to within 1e-6 count as tied (run times
    are sums of time steps, and their differences carry rounding).

    >>> r = signed_rank_test([3.0, 5.0, 1.0, 4.0, -2.0])
    >>> r.statistic, round(r.p_value, 4)                  # ranks 3+5+1+4 of 1..5
    (13.0, 0.0938)
    >>> round(float(_sps.wilcoxon([3.0, 5.0, 1.0, 4.0, -2.0], alternative="greater",
    ...       method="exact").pvalue), 4)
    0.0938
    """
    d = np.asarray(differences, dtype=np.float64).reshape(-1)
    if not np.all(np.isfinite(d)):
        raise ValueError("differences must be finite")
    st = np.zeros(d.size, dtype=object) if strata is None else np.asarray(strata, dtype=object)
    if st.size != d.size:
        raise ValueError("strata differ in length from the differences")
    stat2 = 0  # in doubled ranks
    mean2 = var4 = 0.0
    dists: list[_Dist] = []
    n_used = 0
    for stratum in sorted(set(st.tolist()), key=repr):
        x = d[st == stratum]
        x = x[np.abs(x) > 1e-6]
        if x.size == 0:
            continue
        r2 = np.rint(2 * _sps.rankdata(np.round(np.abs(x), 6))).astype(np.int64)
        stat2 += int(r2[x > 0].sum())
        mean2 += float(r2.sum()) / 2
        var4 += float(np.sum(r2.astype(np.float64) ** 2)) / 4
        dists.append(_flip_distribution(r2))
        n_used += int(x.size)
    if not dists:
        return TestResult(math.nan, 0.0, 0.0, 1.0, alternative, (int(d.size),), (0,), (None,),
                          True)
    z = (stat2 - mean2) / math.sqrt(var4) if var4 > 0 else math.nan
    p = _tail(_convolve_all(dists), stat2, alternative)
    return TestResult(z, stat2 / 2, var4 / 4, p, alternative, (int(d.size),), (n_used,),
                      (None,), True)


def trend_test(covariate: Sequence[float] | FloatArray, times: Sequence[float] | FloatArray,
               events: Sequence[bool] | BoolArray | None = None, *,
               alternative: Alternative = "less") -> TestResult:
    """A censoring-aware trend test of times against a covariate (e.g. team size).

    The statistic is ``T = sum (x_i - mean x) U_i`` with ``U`` the Gehan scores of
    the times over all runs, and its permutation variance is
    ``sum (x - mean x)^2 * sum U^2 / (N - 1)``. ``alternative="less"``: times
    *fall* as the covariate grows. It is a Jonckheere-type test in which pairs
    of runs are weighted by their difference in covariate, and a censored run is
    only ordered against runs it surely outlasted; without censoring
    ``z = sqrt(N - 1) * pearson(x, rank(times))``.

    >>> r = trend_test([2, 2, 4, 4, 6, 6], [50, 60, 40, 45, 30, 20])
    >>> round(r.z, 3), round(r.p_value, 4)
    (-2.138, 0.0163)
    """
    x = np.asarray(covariate, dtype=np.float64).reshape(-1)
    t, e = _arrays(times, events)
    if x.size != t.size:
        raise ValueError("covariate and times differ in length")
    u = gehan_scores(t, e)
    xc = x - x.mean() if x.size else x
    stat = float(np.sum(xc * u))
    var = float(np.sum(xc * xc) * np.sum(u * u) / (x.size - 1)) if x.size > 1 else 0.0
    z = stat / math.sqrt(var) if var > 0 else math.nan
    return TestResult(z, stat, var, _p_value(z, alternative), alternative,
                      (int(t.size),), (int(e.sum()),), (km_median(t, e) if t.size else None,))


# --------------------------------------------------------------------------- parity

def isotonic_decreasing(x: Sequence[float] | FloatArray, y: Sequence[float] | FloatArray, *,
                        weights: Sequence[float] | FloatArray | None = None) -> FloatArray:
    """The least-squares non-increasing fit of ``y`` against ``x`` (pool adjacent violators).

    Returns the fitted value at each ``x`` (in the given order); equal ``x`` get
    one value.

    >>> isotonic_decreasing([2, 3, 4, 5, 6], [100, 110, 80, 90, 60]).tolist()
    [105.0, 105.0, 85.0, 85.0, 60.0]
    """
    xa = np.asarray(x, dtype=np.float64).reshape(-1)
    ya = np.asarray(y, dtype=np.float64).reshape(-1)
    wa = np.ones_like(ya) if weights is None else np.asarray(weights, dtype=np.float64)
    if not (xa.size == ya.size == wa.size):
        raise ValueError("x, y and weights differ in length")
    if xa.size == 0:
        return np.empty(0)
    _, inverse = np.unique(xa, return_inverse=True)
    wsum = np.bincount(inverse, weights=wa)
    ymean = np.bincount(inverse, weights=wa * ya) / wsum
    fit = np.asarray(_isotonic(ymean, weights=wsum, increasing=False).x, dtype=np.float64)
    return fit[inverse]


@dataclass(frozen=True)
class ParityResult:
    """The parity test: the monotone fit per size, residuals, and Gehan's test even < odd."""

    sizes: tuple[int, ...]
    level: tuple[float, ...]  # the per-size restricted mean the fit was made to
    fit: tuple[float, ...]  # the non-increasing fit at each size
    mean_residual_even: float
    mean_residual_odd: float
    test: TestResult


def parity_test(sizes: Sequence[int] | npt.NDArray[np.int64], times: Sequence[float] | FloatArray,
                events: Sequence[bool] | BoolArray | None = None, *,
                tau: float) -> ParityResult:
    """Do even-sized teams take less time than the monotone trend predicts (odd more)?

    1. Per team size, the Kaplan-Meier restricted mean up to ``tau``.
    2. A non-increasing isotonic fit of those against team size, weighted by runs.
    3. Each run's residual ``t_i - fit(size_i)``; a censored run keeps its flag
       (its true residual is at least the one computed from the limit).
    4. Gehan's test, one-sided: even sizes' residuals are lower than odd sizes'.

    A monotone fit cannot follow a zig-zag, so parity shows in the residuals,
    while a smooth trend (which makes neighbours differ) is taken out. This is
    the conservative reading of the claim: parity is seen only where it bends
    the curve against the trend (an odd team no faster than the even team just
    below it, the zig-zag of Fig. 7); an odd-size penalty too small to break
    monotonicity is absorbed by the fit and not detected.

    >>> r = parity_test([2, 2, 3, 3, 4, 4, 5, 5], [90, 92, 108, 110, 70, 72, 88, 90], tau=200)
    >>> r.fit
    (100.0, 100.0, 80.0, 80.0)
    >>> r.test.p_value < 0.05
    True
    """
    s = np.asarray(sizes, dtype=np.int64).reshape(-1)
    t, e = _arrays(times, events)
    if s.size != t.size:
        raise ValueError("sizes and times differ in length")
    us = sorted({int(v) for v in s.tolist()})
    level = [km_restricted_mean(t[s == k], e[s == k], tau=tau).estimate for k in us]
    counts = [int(np.count_nonzero(s == k)) for k in us]
    fit = isotonic_decreasing(us, level, weights=counts)
    fit_by = dict(zip(us, fit.tolist(), strict=True))
    resid = np.minimum(t, tau) - np.array([fit_by[int(k)] for k in s.tolist()])
    even = s % 2 == 0
    test = gehan_test(resid[even], e[even], resid[~even], e[~even], alternative="less")
    return ParityResult(tuple(us), tuple(level), tuple(float(v) for v in fit),
                        float(resid[even].mean()) if even.any() else math.nan,
                        float(resid[~even].mean()) if (~even).any() else math.nan, test)


# --------------------------------------------------------------------------- growth of an effect

@dataclass(frozen=True)
class ContrastResult:
    """A linear-trend contrast of per-size estimates: slope, its standard error, z, p."""

    slope: float
    se: float
    z: float
    p_value: float
    spearman: float  # descriptive: Spearman's rho of the estimates against size


def contrast_trend(x: Sequence[float] | FloatArray, estimates: Sequence[float] | FloatArray,
                   variances: Sequence[float] | FloatArray, *,
                   alternative: Alternative = "greater") -> ContrastResult:
    """Test a linear trend in independent per-point estimates with known variances.

    The slope is the least-squares slope ``sum c_k d_k`` with
    ``c_k = (x_k - mean x) / sum (x - mean x)^2``; its variance is
    ``sum c_k^2 var_k``, which holds whatever the true shape, so the test asks
    whether the linear trend contrast of the true per-size effects is positive
    (``alternative="greater"``). Needs at least two distinct ``x``.

    >>> r = contrast_trend([2, 4, 6], [1.0, 3.0, 5.0], [1.0, 1.0, 1.0])
    >>> r.slope, round(r.se, 4), round(r.p_value, 4)
    (1.0, 0.3536, 0.0023)
    """
    xa = np.asarray(x, dtype=np.float64).reshape(-1)
    d = np.asarray(estimates, dtype=np.float64).reshape(-1)
    v = np.asarray(variances, dtype=np.float64).reshape(-1)
    if not (xa.size == d.size == v.size):
        raise ValueError("x, estimates and variances differ in length")
    xc = xa - xa.mean() if xa.size else xa
    sxx = float(np.sum(xc * xc))
    if xa.size < 2 or sxx == 0:
        return ContrastResult(math.nan, math.nan, math.nan, 1.0, math.nan)
    c = xc / sxx
    slope = float(np.sum(c * d))
    se = math.sqrt(float(np.sum(c * c * np.nan_to_num(v, nan=0.0))))
    z = slope / se if se > 0 else (math.copysign(math.inf, slope) if slope != 0 else math.nan)
    if math.isinf(z):
        p = 0.0 if (z > 0) == (alternative == "greater") or alternative == "two-sided" else 1.0
    else:
        p = _p_value(z, alternative)
    rho = float(_sps.spearmanr(xa, d).statistic) if np.ptp(d) > 0 else math.nan
    return ContrastResult(slope, se, z, p, rho)


# --------------------------------------------------------------------------- multiplicity

def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values, in the order given.

    >>> [round(p, 6) for p in holm([0.01, 0.04, 0.03])]
    [0.03, 0.06, 0.06]
    """
    p = np.asarray(p_values, dtype=np.float64).reshape(-1)
    m = p.size
    if m == 0:
        return []
    if np.any((p < 0) | (p > 1) | ~np.isfinite(p)):
        raise ValueError("p-values must lie in [0, 1]")
    order = np.argsort(p, kind="stable")
    scaled = np.minimum(1.0, (m - np.arange(m)) * p[order])
    adjusted = np.maximum.accumulate(scaled)
    out = np.empty(m)
    out[order] = adjusted
    return [float(v) for v in out]
