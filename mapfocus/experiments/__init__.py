"""The experiments layer: sweeps of simulated runs, their store, statistics, report and figures.

What is here
    * :mod:`mapfocus.experiments.bundle` -- a scenario and every file it
      names, hashed by content.
    * :mod:`mapfocus.experiments.sweep` -- plans and runs many simulations
      (local processes or Dask) into a :mod:`mapfocus.experiments.store`
      (SQLite, exported to Parquet with pyarrow).
    * :mod:`mapfocus.experiments.stats` -- censoring-aware statistics (scipy).
    * :mod:`mapfocus.experiments.report` -- the Markdown report and the
      paper's claims tested; :mod:`mapfocus.experiments.figures` -- the
      numbers behind each figure, handed to :mod:`mapfocus.viz.figures` to draw.
    * :mod:`mapfocus.experiments.robustness` -- the fault scenarios against
      the fault-free runs: completion, stalls, paired completion times.
    * :mod:`mapfocus.experiments.reproduce` -- sweep, figures and report in one call.

What it may import
    Every layer below it: :mod:`mapfocus.errors`, :mod:`mapfocus.diagnostics`,
    ``model``, ``focus``, ``runtime``, ``lang``, ``bt``, ``robot``, ``sim``
    and ``viz``. It draws through ``viz`` and never imports matplotlib
    itself: only :mod:`mapfocus.viz` does.

What it must never import
    The layers above it: ``bench`` and ``cli``.

Importing :mod:`mapfocus.experiments` itself imports no submodule, so
neither scipy, dask, pyarrow nor matplotlib is loaded until a submodule that
needs one is asked for (a sweep's worker processes stay light)::

    >>> import mapfocus.experiments
    >>> mapfocus.experiments.__all__
    []
"""

__all__: list[str] = []
