"""The pymunk simulator of the paper's cooperative foraging.

Everything that knows about pymunk is in :mod:`mapfocus.sim.physics`; the
rest of the package is plain Python over it: :mod:`~mapfocus.sim.world`
(ground truth, task rules, the robots' adapters), :mod:`~mapfocus.sim.sensors`,
:mod:`~mapfocus.sim.radio` and :mod:`~mapfocus.sim.support`.
"""

from mapfocus.sim.world import Delivery, LayoutError, SimRobot, SimWorld

__all__ = ["Delivery", "LayoutError", "SimRobot", "SimWorld"]
