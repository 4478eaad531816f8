"""mapfocus.experiments.report on synthetic rows with known answers."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mapfocus.experiments.report import claims, report, settings
from mapfocus.testing import synthetic_rows


def _verdicts(text: str) -> dict[int, str]:
    return {int(n): v for n, v in
            re.findall(r"\*\*Claim (\d): .*?\*\* — \*\*(REPRODUCED|NOT REPRODUCED)\*\*", text)}


@pytest.fixture(scope="module")
def effect_rows() -> list[dict[str, object]]:
    # focus advantage growing with team size, completion falling with size, odd teams slower
    return synthetic_rows(seed=1, seeds=15, focus_gain=0.6, parity=0.4, fail_rate=0.0)


@pytest.fixture(scope="module")
def null_rows() -> list[dict[str, object]]:
    # focus changes nothing, no trend, no parity (censoring still present)
    return synthetic_rows(seed=2, seeds=15, focus_gain=0.0, trend=False, parity=0.0,
                          time_limit_s=1000.0, fail_rate=0.05)


def test_built_in_effects_are_reproduced(effect_rows: list[dict[str, object]]) -> None:
    text = report(effect_rows)
    assert _verdicts(text) == {1: "REPRODUCED", 2: "REPRODUCED", 3: "REPRODUCED",
                               4: "REPRODUCED"}
    assert any(r["completion_s"] is None for r in effect_rows)  # censored runs are in


def test_no_effect_is_not_reproduced(null_rows: list[dict[str, object]]) -> None:
    assert sum(r["completion_s"] is None for r in null_rows) > 10
    text = report(null_rows)
    assert _verdicts(text) == {1: "NOT REPRODUCED", 2: "NOT REPRODUCED",
                               3: "NOT REPRODUCED", 4: "NOT REPRODUCED"}


def test_parity_alone_is_told_apart() -> None:
    rows = synthetic_rows(seed=3, seeds=15, focus_gain=0.0, parity=0.5, fail_rate=0.0)
    v = {c.number: c.reproduced for c in claims(settings(rows)[0])}
    assert v == {1: False, 2: False, 3: True, 4: True}


def test_focus_that_hurts_is_reported_as_hurting() -> None:
    rows = synthetic_rows(seed=4, seeds=12, focus_gain=-0.5, fail_rate=0.0)
    text = report(rows)
    assert _verdicts(text)[1] == "NOT REPRODUCED"
    assert "**hurts**" in text and "focus hurts at" in text
    assert "focus helps at" not in text


def test_tables_behind_the_figures(effect_rows: list[dict[str, object]]) -> None:
    text = report(effect_rows)
    for heading in ("Fig. 6 table: time to first item home (s)",
                    "Fig. 7 table: mission completion time (s)",
                    "Behaviour switches per robot-minute", "Focus advantage map"):
        assert heading in text
    assert ("| robots | focus | n | censored | mean, censored at limit | KM median | "
            "KM restricted mean [95% CI within 0..limit] |") in text
    # issue 16: the tables' intervals are the figures', inside [0, limit]
    ends = re.findall(r"^\| \d+ \| o(?:n|ff) \|.*\[(-?[\d.]+), (-?[\d.]+)\] \|$", text,
                      flags=re.M)
    assert ends and all(float(lo) >= 0.0 for lo, _ in ends)
    # one row per team size and focus in each time table
    assert len(re.findall(r"^\| 7 \| on \| 15 \|", text, flags=re.M)) == 3
    assert "Pooled stratified Gehan test" in text and "p Holm" in text


def test_mixed_hashes_are_never_pooled() -> None:
    a = synthetic_rows(seed=5, seeds=3, sizes=[2, 3], content_hash="aaaa" * 4)
    b = synthetic_rows(seed=6, seeds=3, sizes=[2, 3], code_hash="bbbb" * 4)
    text = report(a + b)
    assert "2 different (content hash, code hash) groups" in text
    assert "## Group 1 of 2" in text and "## Group 2 of 2" in text
    assert text.count("Results: content") == 2
    one = report(a + b, content_hash="aaaa")
    assert "different (content hash" not in one and "aaaa" in one
    with pytest.raises(ValueError, match="no runs"):
        report(a + b, content_hash="zzzz")
    from mapfocus.experiments.figures import fig6
    with pytest.raises(ValueError, match="never mixed"):
        fig6(a + b, "unused")


def test_ablation_and_map_sections() -> None:
    rows = synthetic_rows(seed=7, seeds=8, sizes=[2, 4, 6], compute_rates=[None, 20.0],
                          focus_gain={None: 0.0, 20.0: 0.8}, ablations={"no-intentions": 0.0},
                          fail_rate=0.0)
    text = report(rows)
    assert "### Ablations" in text and "| no-intentions | free |" in text
    assert "| no-intentions | 20 units/s |" in text
    assert "Claims over all settings" in text
    lines = [ln for ln in text.splitlines() if ln.startswith("- Mission completion time")]
    assert any("compute rate free" in ln and "no detectable difference at any" in ln
               for ln in lines)
    assert any("20 units/s" in ln and "focus helps at" in ln for ln in lines)


def test_small_data_is_untestable_not_reproduced() -> None:
    rows = synthetic_rows(seed=8, seeds=3, sizes=[4])
    v = _verdicts(report(rows))
    assert v[2] == v[3] == v[4] == "NOT REPRODUCED"
    assert "Not testable" in report(rows)


def test_ablation_contribution_interval_counts_the_shared_focus_off_runs_once() -> None:
    """The unpaired contribution (advantage with the mechanism − without it) is the
    ablated focus-on runs' restricted mean − the un-ablated ones': the
    focus-off outcomes are the same on both sides and cancel, so its interval
    comes from the two focus-on groups alone (issue 16: the report once took
    the two advantages' variances, counting the focus-off runs' twice)."""
    import math

    from mapfocus.experiments import stats
    from mapfocus.experiments.report import _contribution, by_size, times

    rows = synthetic_rows(seed=7, seeds=8, sizes=[2, 4], compute_rates=[None],
                          focus_gain=0.5, ablations={"exempt-item": 0.0}, fail_rate=0.0)
    base = next(s for s in settings(rows) if s.on and s.off)
    abl = next(s for s in settings(rows, ablation="exempt-item") if s.on)
    tau = min(float(r["time_limit_s"]) for r in rows)
    diffs, var, var_off = [], 0.0, 0.0
    for k in (2, 4):
        rm = [stats.km_restricted_mean(*times(by_size(g)[k], "completion_s"), tau=tau)
              for g in (base.on, abl.on, base.off)]
        diffs.append(rm[1].estimate - rm[0].estimate)
        var += rm[0].se ** 2 + rm[1].se ** 2
        var_off += rm[2].se ** 2
    c, se = sum(diffs) / 2, math.sqrt(var) / 2
    got = _contribution(abl, base, "completion_s", [2, 4])
    assert got == pytest.approx((c, se))
    # The old interval (off counted twice) was wider by the off runs' variance.
    assert var_off > 0 and math.sqrt(var + 2 * var_off) / 2 > se


def test_ablation_contribution_is_paired_by_seed_when_the_seeds_match() -> None:
    """Issue 16: where the ablated and un-ablated runs share their seeds, the
    contribution is estimated from per-seed differences (their layouts are the
    same), with a t interval across seeds, and the table says "paired"."""
    from mapfocus.experiments import stats

    rows = synthetic_rows(seed=7, seeds=8, sizes=[2, 4], compute_rates=[None],
                          focus_gain=0.5, ablations={"exempt-item": 0.0}, fail_rate=0.0)
    text = report(rows)
    line = next(ln for ln in text.splitlines() if ln.startswith("| exempt-item |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert "paired" in cells[5] and "unpaired" not in cells[5]
    got = [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?", cells[5].split("paired")[0])]
    tau = min(float(r["time_limit_s"]) for r in rows)

    def restricted(r):
        v = r["completion_s"]
        return tau if v is None else min(float(v), tau)

    on = {(r["robots"], r["seed"]): restricted(r) for r in rows
          if r["focus"] == "on" and not r["ablation"]}
    ab = {(r["robots"], r["seed"]): restricted(r) for r in rows
          if r["focus"] == "on" and r["ablation"]}
    seeds = sorted({sd for _, sd in ab})
    assert len(seeds) == 8
    per_seed = [sum(ab[(k, sd)] - on[(k, sd)] for k in (2, 4)) / 2 for sd in seeds]
    m, lo, hi = stats.mean_ci(per_seed)
    assert got == pytest.approx([m, lo, hi], abs=0.051)


def test_paired_secondary_tests_are_reported_beside_the_primary_ones() -> None:
    """Issue 16: the paired-by-seed tests declared in docs/experiments.md appear
    under claims 1 and 2 and as a paired map, and never change a verdict."""
    from mapfocus.experiments import report as rep

    rows = synthetic_rows(seed=3, seeds=10, sizes=[2, 4, 6], compute_rates=[None],
                          focus_gain=0.3, fail_rate=0.0)
    text = report(rows)
    assert text.count("Secondary, paired by seed") == 2  # claims 1 and 2
    assert "Paired by seed (secondary, declared in advance)" in text
    assert "Mission completion time, paired" in text
    s = next(s for s in settings(rows) if s.on and s.off)
    tau = rep.tau_of(list(s.on) + list(s.off))
    # the verdicts are those of the primary tests alone
    no_pairs = rep.Setting(s.ablation, s.compute_rate, s.strength, s.on,
                           tuple(dict(r, seed=int(r["seed"]) + 1000) for r in s.off))
    assert rep.paired_differences(no_pairs.on, no_pairs.off, "completion_s", tau) == {}
    assert [c.reproduced for c in claims(s)] == [c.reproduced for c in claims(no_pairs)]
    # the pooled paired test is the stratified signed-rank test of the differences
    d = rep.paired_differences(s.on, s.off, "first_delivery_s", tau)
    from mapfocus.experiments import stats
    pooled = stats.signed_rank_test([v for k in sorted(d) for v in d[k].values()],
                                    strata=[k for k in sorted(d) for _ in d[k]])
    line = next(ln for c in claims(s) if c.number == 1 for ln in c.lines
                if ln.startswith("Secondary"))
    assert f"Pooled stratified signed-rank test: p = {rep._p(pooled.p_value)}" in line


def test_runs_of_different_regimes_are_never_compared() -> None:
    """Issue 16: overrides other than the time limit (background traffic,
    dynamic items, metric variants) make a regime of their own: a setting per
    regime, labelled with it, and focus-on runs are compared only with the
    focus-off runs of their regime."""
    from mapfocus.experiments.report import regime_of, verdict_table

    quiet = synthetic_rows(seed=2, seeds=4, sizes=[2, 4, 6], compute_rates=[None])
    loud = [dict(r, extra={"background_traffic.rate": 20.0}, completion_s=None,
                 timed_out=True) if r["focus"] == "off" else
            dict(r, extra={"background_traffic.rate": 20.0}) for r in
            synthetic_rows(seed=3, seeds=4, sizes=[2, 4, 6], compute_rates=[None])]
    ss = settings(quiet + loud)
    assert [s.regime for s in ss] == [(), (("background_traffic.rate", "20.0"),)]
    assert all(regime_of(r) == s.regime for s in ss for r in (*s.on, *s.off))
    assert ss[1].label.endswith("background_traffic.rate 20.0")
    assert len(verdict_table(quiet + loud)) > 4
    assert verdict_table(quiet) == []  # one setting: its claims section says it all


def test_plot_of_several_groups_draws_the_atlas_of_every_regime(tmp_path: Path) -> None:
    """Issue 16, point 6: one figure with a row per (group, setting) -- team
    size x compute rate x load x ... -- beside each group's own figures."""
    from mapfocus.experiments import figures

    a = synthetic_rows(seed=5, seeds=3, sizes=[2, 3, 4], content_hash="aaaa" * 4)
    b = synthetic_rows(seed=6, seeds=3, sizes=[2, 3, 4], code_hash="bbbb" * 4,
                       compute_rates=[None, 5.0])
    paths = [p.name for p in figures.plot_all(a + b, tmp_path)]
    assert paths[-2:] == ["advantage_atlas.png", "advantage_atlas.svg"]
    assert (tmp_path / "advantage_atlas.png").stat().st_size > 0
    assert figures.advantage_atlas(a, tmp_path / "one") == []  # one group: its own map says it
