"""The focus layer: the Map Focuser and the locality metrics it filters with.

What is here
    * :mod:`mapfocus.focus.metrics` -- locality metrics (IsLocal), their
      registry and typed parameters: ``radius``, ``fov``, ``everywhere``,
      ``ttl``, ``addressed_to_me``, ... and the combinators.
    * :mod:`mapfocus.focus.config` -- a focus configuration: one metric per
      object type, focus on/off and strength.
    * :mod:`mapfocus.focus.focuser` -- the Map Focuser (section 3.2 and
      Algorithm 1 of the paper): an active entity that keeps filtering the
      world model into the focused map, fully or incrementally.
    * :mod:`mapfocus.focus.small` -- the fast Map Focuser for the small world
      models robots hold (:class:`~mapfocus.focus.small.FastMapFocuser`): the
      same focused map and events as the reference, in plain Python, skipping
      what cannot change.

What it may import
    :mod:`mapfocus.errors`, :mod:`mapfocus.diagnostics`,
    :mod:`mapfocus.registry` and the ``model`` layer.

What it must never import
    ``runtime``, ``lang`` and every layer above them: a focus configuration
    is built from YAML by ``lang``, never the other way round.
"""

__all__: list[str] = []
