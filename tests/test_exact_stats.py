"""Exact p-values of the rank tests against brute-force enumeration (issue 16, point 4).

The dynamic programmes of :mod:`mapfocus.experiments.stats` must give the
share of relabellings (Gehan) or sign flips (signed rank) as extreme as the
data: checked here by enumerating them all on small samples, with censoring,
ties and strata, and against scipy's exact tests where scipy has one.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

from mapfocus.experiments import stats


def _brute_gehan(xt, xe, yt, ye, alternative):
    """Enumerate every relabelling of each stratum (one stratum here)."""
    t = np.concatenate((xt, yt))
    e = np.concatenate((xe, ye))
    u = stats.gehan_scores(t, e)
    n1 = len(xt)
    w = u[:n1].sum()
    ws = [u[list(c)].sum() for c in itertools.combinations(range(len(t)), n1)]
    ws = np.array(ws)
    if alternative == "less":
        return float(np.mean(ws <= w + 1e-9))
    if alternative == "greater":
        return float(np.mean(ws >= w - 1e-9))
    return float(np.mean(np.abs(ws) >= abs(w) - 1e-9))


samples = st.lists(st.tuples(st.integers(1, 8), st.booleans()), min_size=1, max_size=6)


@settings(max_examples=80, deadline=None)
@given(samples, samples, st.sampled_from(["less", "greater", "two-sided"]))
def test_exact_gehan_equals_enumeration(x, y, alternative):
    xt = np.array([float(a) for a, _ in x])
    xe = np.array([b for _, b in x])
    yt = np.array([float(a) for a, _ in y])
    ye = np.array([b for _, b in y])
    r = stats.gehan_test(xt, xe, yt, ye, alternative=alternative)
    if r.variance == 0:
        assert r.p_value == 1.0
        return
    assert r.exact
    assert math.isclose(r.p_value, _brute_gehan(xt, xe, yt, ye, alternative), abs_tol=1e-9)


def test_exact_gehan_matches_scipy_mann_whitney_without_censoring():
    rng = np.random.default_rng(4)
    x, y = rng.normal(0, 1, 9), rng.normal(0.8, 1, 11)
    r = stats.gehan_test(x, None, y, None, alternative="less")
    ref = sps.mannwhitneyu(x, y, alternative="less", method="exact").pvalue
    assert r.exact and math.isclose(r.p_value, float(ref), rel_tol=1e-9)


def test_stratified_exact_gehan_is_the_convolution_of_the_strata():
    # two strata, enumerated jointly: every relabelling within each stratum
    xt1, yt1 = np.array([1.0, 2.0, 6.0]), np.array([3.0, 5.0, 7.0])
    xt2, yt2 = np.array([10.0, 30.0]), np.array([20.0, 40.0, 50.0])
    u1 = stats.gehan_scores(np.concatenate((xt1, yt1)))
    u2 = stats.gehan_scores(np.concatenate((xt2, yt2)))
    w = u1[:3].sum() + u2[:2].sum()
    ws = [u1[list(a)].sum() + u2[list(b)].sum()
          for a in itertools.combinations(range(6), 3)
          for b in itertools.combinations(range(5), 2)]
    brute = float(np.mean(np.array(ws) <= w))
    r = stats.gehan_test(np.concatenate((xt1, xt2)), None, np.concatenate((yt1, yt2)), None,
                         alternative="less", x_strata=[1, 1, 1, 2, 2], y_strata=[1, 1, 1, 2, 2, 2])
    assert r.exact and math.isclose(r.p_value, brute, abs_tol=1e-12)


def test_three_against_three_cannot_reach_below_one_in_twenty():
    # The normal approximation gives p = 0.0247 here, a value no relabelling reaches.
    r = stats.gehan_test([1, 2, 3], None, [4, 5, 6], None, alternative="less")
    assert r.exact and math.isclose(r.p_value, 1 / 20)
    assert stats._p_value(r.z, "less") < 0.03


def test_large_strata_fall_back_to_the_normal_approximation():
    rng = np.random.default_rng(1)
    n = stats.EXACT_MAX_RUNS // 2 + 1
    r = stats.gehan_test(rng.normal(size=n), None, rng.normal(size=n), None)
    assert not r.exact and math.isclose(r.p_value, stats._p_value(r.z, "less"))


def _brute_signed_rank(d, alternative):
    d = np.asarray([v for v in d if abs(v) > 1e-6])
    r = sps.rankdata(np.abs(d))
    obs = r[d > 0].sum()
    sums = np.array([sum(ri for ri, s in zip(r, signs, strict=True) if s)
                     for signs in itertools.product([0, 1], repeat=len(d))])
    if alternative == "greater":
        return float(np.mean(sums >= obs - 1e-9))
    if alternative == "less":
        return float(np.mean(sums <= obs + 1e-9))
    mean = r.sum() / 2
    return float(np.mean(np.abs(sums - mean) >= abs(obs - mean) - 1e-9))


@settings(max_examples=80, deadline=None)
@given(st.lists(st.integers(-6, 6), min_size=1, max_size=10),
       st.sampled_from(["less", "greater", "two-sided"]))
def test_exact_signed_rank_equals_enumeration_with_ties_and_zeros(d, alternative):
    r = stats.signed_rank_test([float(v) for v in d], alternative=alternative)
    if all(v == 0 for v in d):
        assert r.p_value == 1.0
        return
    assert math.isclose(r.p_value, _brute_signed_rank(d, alternative), abs_tol=1e-9)


def test_signed_rank_matches_scipy_without_ties():
    d = [12.5, -3.0, 7.25, 30.0, 4.5, -1.0, 9.0, 15.5, 2.0, -6.5, 22.0, 5.75]
    for alt in ("greater", "less", "two-sided"):
        r = stats.signed_rank_test(d, alternative=alt)
        ref = sps.wilcoxon(d, alternative=alt, method="exact").pvalue
        assert math.isclose(r.p_value, float(ref), rel_tol=1e-9), alt


def test_stratified_signed_rank_convolves_the_strata():
    d1, d2 = [3.0, -1.0, 2.0], [5.0, 4.0, -6.0, 1.0]
    r1 = sps.rankdata(np.abs(d1))
    r2 = sps.rankdata(np.abs(d2))
    obs = r1[np.array(d1) > 0].sum() + r2[np.array(d2) > 0].sum()
    sums = [sum(a for a, s in zip(r1, s1, strict=True) if s)
            + sum(b for b, s in zip(r2, s2, strict=True) if s)
            for s1 in itertools.product([0, 1], repeat=3)
            for s2 in itertools.product([0, 1], repeat=4)]
    brute = float(np.mean(np.array(sums) >= obs))
    r = stats.signed_rank_test(d1 + d2, strata=[1, 1, 1, 2, 2, 2, 2])
    assert math.isclose(r.p_value, brute, abs_tol=1e-12)
    assert r.statistic == obs


def test_differences_equal_within_rounding_are_tied():
    # 148.1 - 59.4 is 88.7 but not as a float
    a, b = 148.1 - 59.4, 88.7
    assert a != b
    r = stats.signed_rank_test([a, b, -1.0])
    assert r.statistic == 2.5 + 2.5


def test_signed_rank_refuses_non_finite():
    with pytest.raises(ValueError, match="finite"):
        stats.signed_rank_test([1.0, math.nan])
