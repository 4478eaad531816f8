"""mapfocus.experiments.stats against scipy and by hand: censoring, Holm, isotonic residuals."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import stats as sps
from scipy.optimize import isotonic_regression

from mapfocus.experiments import stats

# --------------------------------------------------------------------------- Kaplan-Meier


def test_kaplan_meier_matches_scipy_ecdf() -> None:
    rng = np.random.default_rng(1)
    t = np.round(rng.exponential(50, 40), 1)
    e = rng.random(40) < 0.7
    ev, s = stats.kaplan_meier(t, e)
    ref = sps.ecdf(sps.CensoredData(uncensored=t[e], right=t[~e])).sf
    np.testing.assert_allclose(ev, ref.quantiles[np.isin(ref.quantiles, t[e])])
    np.testing.assert_allclose(s, ref.evaluate(ev))


def test_km_median_without_censoring_is_the_sample_median() -> None:
    for values in ([3.0, 1.0, 2.0], [4.0, 1.0, 3.0, 2.0], [5.0, 5.0, 1.0, 9.0, 2.0, 7.0]):
        assert stats.km_median(values) == pytest.approx(float(np.median(values)))


def test_km_median_with_censoring_by_hand() -> None:
    # S: 1 -> 5/6 at 1 -> 5/6*3/4=0.625 at 3 -> 0.625*2/3=0.4167 at 4
    t = [1, 2, 3, 4, 10, 10]
    e = [True, False, True, True, False, False]
    assert stats.km_median(t, e) == 4.0
    # most runs censored at the limit: the median is not reached
    assert stats.km_median([100, 100, 100, 20], [False, False, False, True]) is None


def test_restricted_mean_without_censoring_is_the_mean_with_the_t_interval() -> None:
    rng = np.random.default_rng(3)
    x = rng.gamma(4, 30, 12)
    r = stats.km_restricted_mean(x, tau=float(x.max()) + 1)
    m, lo, hi = stats.mean_ci(x)
    assert r.estimate == pytest.approx(m)
    assert (r.low, r.high) == pytest.approx((lo, hi))
    ref = sps.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=sps.sem(x))
    assert (lo, hi) == pytest.approx(ref)


def test_restricted_mean_with_censoring_by_hand() -> None:
    # S = 1 on [0, 10), 3/4 on [10, 20), 1/2 on [20, 40]; area = 10 + 7.5 + 10 = 27.5
    t = [10, 20, 40, 40]
    e = [True, True, False, False]
    r = stats.km_restricted_mean(t, e, tau=40)
    assert r.estimate == pytest.approx(27.5)
    assert r.censored == 2
    # A(10) = 7.5 + 10 = 17.5, A(20) = 10; var = 17.5^2/(4*3) + 10^2/(3*2), times 4/3
    var = (17.5**2 / 12 + 100 / 6) * 4 / 3
    assert r.se == pytest.approx(math.sqrt(var))
    # times beyond tau count as tau
    assert stats.km_restricted_mean([10, 50], tau=40).estimate == pytest.approx(25.0)


def test_restricted_mean_all_censored_is_the_limit() -> None:
    r = stats.km_restricted_mean([600.0] * 5, [False] * 5, tau=600.0)
    assert (r.estimate, r.low, r.high, r.censored) == (600.0, 600.0, 600.0, 5)


# --------------------------------------------------------------------------- Gehan


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gehan_without_censoring_is_mann_whitney(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x = np.round(rng.normal(10, 3, 7))  # rounding makes ties
    y = np.round(rng.normal(12, 3, 8))
    for alt in ("less", "greater", "two-sided"):
        r = stats.gehan_test(x, None, y, None, alternative=alt)
        # the exact p-value with ties: scipy's permutation test of the U statistic
        ref = sps.mannwhitneyu(x, y, alternative=alt, method=sps.PermutationMethod(
            n_resamples=math.inf))
        # (two-sided: scipy doubles the smaller tail, this test takes |W| as extreme;
        # that one is checked by enumeration in test_exact_stats.py)
        assert r.exact
        if alt != "two-sided":
            assert r.p_value == pytest.approx(float(ref.pvalue), rel=1e-9)
        # and z is the normal approximation's
        asym = sps.mannwhitneyu(x, y, alternative=alt, method="asymptotic",
                                use_continuity=False)
        assert stats._p_value(r.z, alt) == pytest.approx(float(asym.pvalue), rel=1e-9)
        # W = #(x > y) - #(x < y) = 2 U - n_x n_y
        assert r.statistic == pytest.approx(2 * float(
            sps.mannwhitneyu(x, y, method="asymptotic").statistic) - x.size * y.size)


def test_gehan_censoring_orders_only_sure_pairs() -> None:
    # a censored run at 5 is surely slower than events before 5, unordered with later ones
    u = stats.gehan_scores([2, 5, 7, 5], [True, False, True, True])
    # run0 (2, ev): faster than all 3 -> -3
    # run1 (5, cens): slower than 2 and than event at 5 -> +2, unordered with 7
    # run2 (7, ev): slower than 2 and 5(ev) -> +2, unordered with the censored 5
    # run3 (5, ev): slower than 2, faster than 7 and than the censored 5 -> -1
    assert u.tolist() == [-3.0, 2.0, 2.0, -1.0]
    assert u.sum() == 0


def test_gehan_censored_runs_are_not_dropped() -> None:
    # focus on: all deliver at 100 s; off: most never deliver before the 600 s limit
    on_t, on_e = [100.0] * 8, [True] * 8
    off_t, off_e = [90.0, 95.0] + [600.0] * 6, [True, True] + [False] * 6
    r = stats.gehan_test(on_t, on_e, off_t, off_e, alternative="less")
    assert r.p_value < 0.05
    assert r.medians == (100.0, None)
    # dropping the censored runs would reverse the conclusion
    dropped = stats.gehan_test(on_t, on_e, off_t[:2], off_e[:2], alternative="less")
    assert dropped.p_value > 0.5


def test_gehan_no_information_gives_p_one() -> None:
    r = stats.gehan_test([600, 600], [False, False], [600, 600], [False, False])
    assert math.isnan(r.z)
    assert r.p_value == 1.0


def test_gehan_stratified_sums_within_strata() -> None:
    # runs are compared only within their stratum
    x = [1, 2, 101, 102]
    y = [3, 4, 103, 104]
    xs, ys = [2, 2, 4, 4], [2, 2, 4, 4]
    strat = stats.gehan_test(x, None, y, None, x_strata=xs, y_strata=ys)
    a = stats.gehan_test(x[:2], None, y[:2], None)
    b = stats.gehan_test(x[2:], None, y[2:], None)
    assert strat.statistic == a.statistic + b.statistic
    assert strat.variance == pytest.approx(a.variance + b.variance)
    with pytest.raises(ValueError, match="strata"):
        stats.gehan_test(x, None, y, None, x_strata=xs)


# --------------------------------------------------------------------------- trend


def test_trend_without_censoring_is_pearson_on_ranks() -> None:
    rng = np.random.default_rng(5)
    size = np.repeat(np.arange(2, 9), 4)
    t = 500 / size + rng.normal(0, 20, size.size)
    r = stats.trend_test(size, t)
    rho = sps.pearsonr(size, sps.rankdata(t)).statistic
    assert r.z == pytest.approx(rho * math.sqrt(size.size - 1))
    assert r.p_value < 0.001


def test_trend_censored_at_the_limit_is_conservative() -> None:
    size = [2, 2, 2, 4, 4, 4, 6, 6, 6]
    t = [600, 600, 600, 300, 320, 600, 200, 210, 220]
    e = [False, False, False, True, True, False, True, True, True]
    r = stats.trend_test(size, t, e)
    assert r.p_value < 0.05
    # no trend: p large either way
    flat = stats.trend_test(size, [100, 200, 300] * 3)
    assert flat.p_value == pytest.approx(0.5)


# --------------------------------------------------------------------------- parity


def test_isotonic_decreasing_pools_violators_and_matches_scipy() -> None:
    assert stats.isotonic_decreasing([2, 3, 4], [10, 20, 5]).tolist() == [15.0, 15.0, 5.0]
    # repeated x: one value per x, weights are the counts
    fit = stats.isotonic_decreasing([2, 2, 3], [10, 12, 20])
    assert fit.tolist() == pytest.approx([14.0, 14.0, 14.0])
    y = np.array([5.0, 7.0, 3.0, 4.0, 1.0])
    ref = -np.asarray(isotonic_regression(-y).x)
    np.testing.assert_allclose(stats.isotonic_decreasing(range(5), y), ref)
    assert np.all(np.diff(stats.isotonic_decreasing(range(5), y)) <= 0)


def test_parity_detects_even_better_and_ignores_a_smooth_trend() -> None:
    rng = np.random.default_rng(7)
    size = np.repeat(np.arange(2, 11), 10)
    trend = 2000 / size
    zig = trend * np.where(size % 2 == 1, 1.4, 1.0)
    noisy = lambda m: m * rng.lognormal(0, 0.08, m.size)  # noqa: E731
    with_parity = stats.parity_test(size, noisy(zig), tau=5000)
    assert with_parity.test.p_value < 0.01
    assert with_parity.mean_residual_even < 0 < with_parity.mean_residual_odd
    assert all(a >= b for a, b in zip(with_parity.fit, with_parity.fit[1:], strict=False))
    without = stats.parity_test(size, noisy(trend), tau=5000)
    assert without.test.p_value > 0.05
    # a pure trend: comparing each even size with the odd one after it (raw neighbours)
    # would find odd teams better, only because they are larger; the residuals show nothing
    assert without.mean_residual_even == pytest.approx(0.0, abs=10)


def test_parity_keeps_censored_runs_censored() -> None:
    size = [2, 2, 3, 3, 4, 4, 5, 5]
    t = [300, 310, 600, 600, 200, 210, 600, 600]
    e = [True, True, False, False, True, True, False, False]
    r = stats.parity_test(size, t, e, tau=600)
    assert r.test.events == (4, 0)
    assert r.test.p_value < 0.05


# --------------------------------------------------------------------------- advantage growth


def test_contrast_trend_by_hand() -> None:
    r = stats.contrast_trend([2, 3, 4], [0.0, 1.0, 2.0], [0.25, 0.25, 0.25])
    # c = (-1, 0, 1) / 2, slope 1, var = 2 * 0.25 / 4
    assert r.slope == pytest.approx(1.0)
    assert r.se == pytest.approx(math.sqrt(0.125))
    assert r.p_value == pytest.approx(float(sps.norm.sf(1 / math.sqrt(0.125))))
    assert r.spearman == pytest.approx(1.0)
    assert stats.contrast_trend([2, 3, 4], [2.0, 1.0, 0.0], [1, 1, 1]).p_value > 0.9
    assert stats.contrast_trend([3], [1.0], [1.0]).p_value == 1.0
    # zero variance (e.g. every run censored): a certain slope
    assert stats.contrast_trend([2, 4], [0.0, 5.0], [0.0, 0.0]).p_value == 0.0


# --------------------------------------------------------------------------- Holm


def test_holm_by_hand() -> None:
    assert stats.holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert stats.holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])
    assert stats.holm([]) == []
    with pytest.raises(ValueError):
        stats.holm([1.2])


@given(st.lists(st.floats(0, 1), min_size=1, max_size=12))
def test_holm_is_monotone_bounded_and_not_below_raw(p: list[float]) -> None:
    adj = stats.holm(p)
    assert all(0 <= a <= 1 for a in adj)
    assert all(a >= r for a, r in zip(adj, p, strict=True))
    order = np.argsort(p, kind="stable")
    ranked = [adj[i] for i in order]
    assert all(a <= b for a, b in itertools.pairwise(ranked))


times = st.lists(st.tuples(st.integers(1, 20), st.booleans()), min_size=1, max_size=15)


@given(times, times, st.sampled_from(["less", "greater", "two-sided"]))
def test_gehan_p_values_lie_in_unit_interval(x: list[tuple[int, bool]],
                                             y: list[tuple[int, bool]], alt: str) -> None:
    r = stats.gehan_test([a for a, _ in x], [b for _, b in x], [a for a, _ in y],
                         [b for _, b in y], alternative=alt)  # type: ignore[arg-type]
    assert 0.0 <= r.p_value <= 1.0
    less = stats.gehan_test([a for a, _ in x], [b for _, b in x], [a for a, _ in y],
                            [b for _, b in y], alternative="less")
    greater = stats.gehan_test([a for a, _ in x], [b for _, b in x], [a for a, _ in y],
                               [b for _, b in y], alternative="greater")
    if not math.isnan(less.z):
        # exact: P(W <= w) + P(W >= w) = 1 + P(W = w); normal: exactly 1
        total = less.p_value + greater.p_value
        assert total >= 1.0 - 1e-9 if less.exact else total == pytest.approx(1.0)
        assert total <= 2.0 + 1e-9


@given(st.lists(st.tuples(st.integers(2, 8), st.integers(1, 30), st.booleans()),
                min_size=2, max_size=30))
def test_trend_and_parity_p_values_lie_in_unit_interval(
        runs: list[tuple[int, int, bool]]) -> None:
    size = [a for a, _, _ in runs]
    t = [b for _, b, _ in runs]
    e = [c for _, _, c in runs]
    assert 0.0 <= stats.trend_test(size, t, e).p_value <= 1.0
    assert 0.0 <= stats.parity_test(size, t, e, tau=30).test.p_value <= 1.0
    u = stats.gehan_scores(t, e)
    assert u.sum() == 0
