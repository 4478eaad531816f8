"""The robot layer: what runs on one robot, simulated or real.

What is here
    * :mod:`mapfocus.robot.adapter` -- :class:`~mapfocus.robot.adapter.RobotAdapter`,
      the hardware boundary: pose, gripper, motion commands, radio, sensors.
    * :mod:`mapfocus.robot.actions` -- the action primitives (py_trees
      behaviours) that LLBs bind; :mod:`mapfocus.robot.coop` -- the cooperative
      ones of NEGOTIATE and BRING-ITEM-TO-HOME.
    * :mod:`mapfocus.robot.protocols` -- runs the protocols declared in YAML
      (``protocols:``; the recruitment handshake is ``behaviours/recruit.yaml``).
    * :mod:`mapfocus.robot.avoidance` -- range-scanner obstacle avoidance.
    * :mod:`mapfocus.robot.compiler` -- one robot's rules compiled into its
      brain: the Selector's automaton and a py_trees tree.
    * :mod:`mapfocus.robot.team` -- a team of compiled robots over any world
      that implements :class:`mapfocus.model.world.World`.
    * :mod:`mapfocus.robot.compute` -- the one processor per robot that bounded
      computation gives its Focuser, messages, tree and Selector to share.

What it may import
    Every layer below it: :mod:`mapfocus.errors`, :mod:`mapfocus.diagnostics`,
    :mod:`mapfocus.registry`, ``model``, ``focus``, ``runtime``, ``lang`` and
    ``bt``; py_trees and numpy.

What it must never import
    ``sim``, ``viz``, ``experiments``, ``bench`` or the CLI: a real robot runs
    this layer without a simulator.
"""

__all__: list[str] = []
