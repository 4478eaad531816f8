"""The model layer: what a robot knows, and the only code that changes it.

What is here
    * :mod:`mapfocus.model.space` -- the generalised space GS = R^3 ∪
      {EveryWhere}: points, the EveryWhere symbol, distances and bearings.
    * :mod:`mapfocus.model.worldobject` -- world objects (id, type, location
      in GS, attributes, timestamp, source).
    * :mod:`mapfocus.model.objecttypes` -- declared object and message types.
    * :mod:`mapfocus.model.robotstate` -- a robot's own state (pose, held item,
      partner, behaviour), which metrics and conditions read.
    * :mod:`mapfocus.model.messages` -- messages, and what a received message
      becomes in the world model.
    * :mod:`mapfocus.model.worldmodel` -- the world model: an unordered set of
      objects, read-only snapshots (SerialCopy), a change log.
    * :mod:`mapfocus.model.modeler` -- the World Modeler (section 3.1 of the
      paper), the only writer, and the sensor-processor protocol.
    * :mod:`mapfocus.model.focusedmap` -- the focused map the Map Focuser
      writes and the Selector reads.
    * :mod:`mapfocus.model.perception` -- camera frames and range scans, and
      how the World Modeler interprets them, for every world alike.
    * :mod:`mapfocus.model.world` -- the :class:`~mapfocus.model.world.World`
      protocol (robots, a clock that steps) every world implements.
    * :mod:`mapfocus.model.layout` -- where a scenario's items and robots
      start, and whether they fit, without a simulator.

What it may import
    Only :mod:`mapfocus.errors`, :mod:`mapfocus.diagnostics`,
    :mod:`mapfocus.registry`, the standard library and numpy.

What it must never import
    Any other layer of mapfocus (``focus`` and everything above it), and no
    optional package: every robot, simulated or real, carries this layer.
"""

__all__: list[str] = []
