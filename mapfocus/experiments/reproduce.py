"""Reproduce the paper's figures: a sweep, its figures and its report, in one call.

:func:`reproduce` plans the sweep of section 4.5 (team sizes x seeds x focus
on and off), runs what the store does not hold yet (:func:`~mapfocus.experiments.sweep.sweep`),
then draws the figures (:func:`mapfocus.experiments.figures.plot_all`) and writes the report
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

__all__ = ["FULL", "QUICK", "Preset", "Reproduction", "reproduce"]


@dataclass(frozen=True)
class Preset:
    """The size of a sweep: its team sizes, its seeds, and the simulated
    seconds of each run (None: the scenario file's ``time_limit``).

    Frozen: a preset is a constant; to run another sweep, pass
    ``team_sizes``, ``seeds`` or ``time_limit`` to :func:`reproduce`.

    >>> QUICK.time_limit, len(QUICK.team_sizes) * len(QUICK.seeds) * 2  # runs: focus on and off
    (600.0, 24)
    """

    team_sizes: tuple[int, ...]
    seeds: tuple[int, ...]
    time_limit: float | None


#: The reduced sweep: fits in at most 5 minutes on 2 cores.
QUICK = Preset(team_sizes=(2, 3, 4, 5), seeds=(1, 2, 3), time_limit=600.0)
#: The full sweep: the paper's team sizes, 30 seeds, the scenario's time limit.
FULL = Preset(team_sizes=tuple(range(2, 11)), seeds=tuple(range(1, 31)), time_limit=None)


@dataclass
class Reproduction:
    """Where everything went, and what the sweep did."""

    db: Path
    report: Path
    figures: list[Path] = field(default_factory=list)
    sweep: SweepReport | None = None


def reproduce(scenario: str | Path, out_dir: str | Path, *, quick: bool = False,
              team_sizes: Sequence[int] | None = None, seeds: Sequence[int] | None = None,
              time_limit: float | None = None, workers: int | None = None,
              progress: bool = True) -> Reproduction:
    """Run the Fig. 6 / Fig. 7 sweep of ``scenario`` into ``out_dir``
    (``results.sqlite``, ``figures/``, ``report.md``); resumable.

    The sweep is the :data:`QUICK` preset if ``quick``, else :data:`FULL`;
    ``team_sizes``, ``seeds`` and ``time_limit`` (simulated seconds per run),
    when given, override the preset's. Runs the store already holds are
    skipped, so the same call after a crash completes the sweep. Raises
    :class:`ValueError` (before anything runs) for an override the scenario
    refuses, e.g. a time limit that is not > 0.
    """
    preset = QUICK if quick else FULL
    limit = preset.time_limit if time_limit is None else time_limit
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    bundle = bundle_scenario(scenario)
    tasks = plan(bundle, team_sizes=preset.team_sizes if team_sizes is None else team_sizes,
                 seeds=preset.seeds if seeds is None else seeds, focus=["on", "off"],
                 extra={} if limit is None else {"time_limit": limit})
    result = Reproduction(out / "results.sqlite", out / "report.md")
    with ResultStore(result.db) as store:
        result.sweep = sweep(tasks, store, workers=workers, progress=progress)
        rows = store.rows(content_hash=bundle.content_hash, code_hash=tasks[0].key.code_hash)
    from mapfocus.experiments.figures import plot_all
    from mapfocus.experiments.report import report

    result.figures = plot_all(rows, out / "figures")
    result.report.write_text(report(rows), encoding="utf-8")
    return result
