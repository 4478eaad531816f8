"""``mapfocus bench focus`` runs end to end and reports every figure (no timing asserted)."""

from __future__ import annotations

import json

import pytest

from mapfocus.bench import focus as bench_focus
from mapfocus.cli import main


def test_bench_focus_reports_all_figures(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "focus", "--quick", "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["m_full"] == 20_000 and figures["k_changed"] == 100
    for key in ("full_pass_s", "python_loop_s", "numpy_floor_s", "refocus_small_s",
                "refocus_large_s", "world_model_bytes_per_object"):
        assert figures[key] > 0
    # the focused map at the end: items within 1.5 m plus the 100 EveryWhere messages
    assert figures["focused_size_large"] >= 100
    # the small-map workload, every size even with --quick
    rows = figures["small_maps"]
    assert [r["n_objects"] for r in rows] == [20, 50, 100, 200]
    for r in rows:
        assert r["robots"] == 100 and r["masks_checked"] == 100 * 4
        for key in ("refocus_us", "full_pass_us", "python_us", "batched_us"):
            assert r[key] > 0


def test_bench_report_judges_only_at_the_target_sizes() -> None:
    r = bench_focus.run(m_full=2_000, m_small=1_000, m_large=3_000, repeats=2, small_sizes=())
    text = bench_focus.report(r)
    assert "not judged" in text and "MISSED" not in text
