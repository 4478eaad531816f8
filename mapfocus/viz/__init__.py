"""The viz layer: pictures of what the layers below hold and do, drawn with matplotlib.

What is here
    * :mod:`mapfocus.viz.graphs` -- behaviours, the Selector and behaviour
      trees as networkx graphs (plain data, no drawing).
    * :mod:`mapfocus.viz.graphdraw` -- those graphs drawn (SVG, PNG).
    * :mod:`mapfocus.viz.arena` -- a simulated run read back from its trace:
      the arena (Fig. 4), one robot's map focus (Fig. 5), animations.
    * :mod:`mapfocus.viz.figures` -- charts from plain numbers: points with
      confidence intervals, lines over categories, heat maps.

What it may import
    The layers below it: :mod:`mapfocus.errors`, :mod:`mapfocus.diagnostics`,
    ``model``, ``focus``, ``runtime``, ``lang``, ``bt``, ``robot`` and ``sim``.
    This is the only layer that may import matplotlib (and the one place
    Pillow is used, for animations).

What it must never import
    The layers above it: ``experiments``, ``bench`` and ``cli``. A figure of
    a sweep is computed in :mod:`mapfocus.experiments.figures` (restricted
    means, intervals, advantages) and only *drawn* here, from the numbers it
    is handed; nothing here knows what a run, a row or a statistic is.

Importing :mod:`mapfocus.viz` itself imports no submodule, so matplotlib is
not loaded until a submodule that draws is asked for::

    >>> import mapfocus.viz
    >>> mapfocus.viz.__all__
    []
"""

__all__: list[str] = []
