"""The bench layer: ``mapfocus bench ...``, the code and its baselines side by side.

What is here
    * :mod:`mapfocus.bench.focus` -- the Map Focuser against a plain-Python
      Algorithm 1 and a numpy floor.
    * :mod:`mapfocus.bench.tick` -- lean against stock py_trees ticks, with the
      bound leaf work puts on any engine.
    * :mod:`mapfocus.bench.sweep` -- a small sweep on one worker and on all cores.
    * :mod:`mapfocus.bench.sim` -- the whole simulation: speed, where the wall
      time goes, and its floors (raw pymunk, the physics layer, leaf work).

What it may import
    Every layer below it, up to and including ``experiments``.

What it must never import
    The CLI, which is above it and only calls it.
"""

__all__: list[str] = []
