"""Reproduce the paper's figures: a sweep, its figures and its report, in one call.

:func:`reproduce` plans the sweep of section 4.5 (team sizes x seeds x focus
on and off), runs what the store does not hold yet (:func:`~mapfocus.experiments.sweep.sweep`),
then draws the figures (:func:`mapfocus.viz.figures.plot_all`) and writes the report
(:func:`mapfocus.experiments.report.report`) of the runs of this content and code hash
only. ``mapfocus reproduce`` is the command; ``--quick`` is a reduced sweep
that fits in a few minutes on two cores, the default the full one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from mapfocus.experiments.bundle import bundle_scenario
from mapfocus.experiments.store import ResultStore
from mapfocus.experiments.sweep import SweepReport, plan, sweep

#: The reduced sweep: fits in at most 5 minutes on 2 cores.
QUICK = {"team_sizes": (2, 3, 4, 5), "seeds": (1, 2, 3), "time_limit": 600.0}
#: The full sweep: the paper's team sizes, 30 seeds, the scenario's time limit.
FULL = {"team_sizes": tuple(range(2, 11)), "seeds": tuple(range(1, 31)), "time_limit": None}


@dataclass
class Reproduction:
    """Where everything went, and what the sweep did."""

    db: Path
    report: Path
    figures: list[Path] = field(default_factory=list)
    sweep: SweepReport | None = None


def reproduce(scenario: str | Path, out_dir: str | Path, *, quick: bool = False,
              team_sizes: Sequence[int] | None = None, seeds: Sequence[int] | None = None,
              workers: int | None = None, progress: bool = True) -> Reproduction:
    """Run the Fig. 6 / Fig. 7 sweep of ``scenario`` into ``out_dir``
    (``results.sqlite``, ``figures/``, ``report.md``); resumable."""
    spec = QUICK if quick else FULL
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    bundle = bundle_scenario(scenario)
    limit = spec["time_limit"]
    tasks = plan(bundle, team_sizes=team_sizes or spec["team_sizes"],  # type: ignore[arg-type]
                 seeds=seeds or spec["seeds"], focus=["on", "off"],  # type: ignore[arg-type]
                 extra={} if limit is None else {"time_limit": limit})
    result = Reproduction(out / "results.sqlite", out / "report.md")
    with ResultStore(result.db) as store:
        result.sweep = sweep(tasks, store, workers=workers, progress=progress)
        rows = store.rows(content_hash=bundle.content_hash, code_hash=tasks[0].key.code_hash)
    from mapfocus.experiments.report import report
    from mapfocus.viz.figures import plot_all

    result.figures = plot_all(rows, out / "figures")
    result.report.write_text(report(rows), encoding="utf-8")
    return result
