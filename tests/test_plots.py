"""mapfocus.viz.figures writes readable PNG and SVG figures from rows."""

from __future__ import annotations

from pathlib import Path

import pytest

from mapfocus.experiments.report import synthetic_rows
from mapfocus.viz import figures as plots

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
    assert {p.parent.name for p in paths} == {"a" * 12 + "-" + "decade" * 2,
                                             "b" * 12 + "-" + "decade" * 2}
