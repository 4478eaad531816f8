"""The sim layer: the worlds robots run in when they are not real.

What is here
    * :mod:`mapfocus.sim.world` -- the pymunk simulator of the paper's
      cooperative foraging: ground truth, the task rules, the robots'
      adapters (:class:`~mapfocus.sim.world.SimWorld`); pymunk itself only in
      :mod:`mapfocus.sim.physics`; the radio (:mod:`mapfocus.sim.radio`), the
      support ledger (:mod:`mapfocus.sim.support`), what the sensors
      acquire (:mod:`mapfocus.sim.sensors`) and the scenario's faults as
      they play out (:mod:`mapfocus.sim.faults`).
    * :mod:`mapfocus.sim.kinematic` -- the scripted kinematic backend: points,
      no physics (:class:`~mapfocus.sim.kinematic.ScriptedWorld`), the
      template of a real robot's adapter.
    * :mod:`mapfocus.sim.demo` -- ``mapfocus demo``: one robot's data flow.
    * :mod:`mapfocus.sim.run` -- ``mapfocus run``: a scenario run to its end,
      its trace and summary; :mod:`mapfocus.sim.trace` -- the trace's digest.
    * :mod:`mapfocus.sim.monitor` -- watching a run without changing it: a
      Groot2 server per robot (``--monitor``), ``.btlog`` files (``--btlog``),
      pacing (``--pace``).

    Every world here is a :class:`mapfocus.model.world.World`; their cameras
    and range scanners are the model's (:mod:`mapfocus.model.perception`),
    which interprets readings alike for every world, and the pymunk world's
    layout is the model's too (:mod:`mapfocus.model.layout`).

What it may import
    The layers below it: :mod:`mapfocus.errors`, :mod:`mapfocus.diagnostics`,
    ``model``, ``focus``, ``runtime``, ``lang``, ``bt`` and ``robot``; numpy,
    and pymunk (in :mod:`mapfocus.sim.physics` only).

What it must never import
    ``viz``, ``experiments``, ``bench`` or the CLI, and never matplotlib: a
    run writes a trace, and pictures are drawn from it by ``viz``.
"""

from mapfocus.sim.world import Delivery, LayoutError, SimRobot, SimWorld

__all__ = ["Delivery", "LayoutError", "SimRobot", "SimWorld"]
