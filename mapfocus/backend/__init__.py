"""Backends: what the robot adapters (:mod:`mapfocus.adapter`) run on.

* :mod:`mapfocus.backend.scripted` -- a kinematic world of points, with a
  seeded lossy radio: for tests, and the template for a real robot's adapter.
"""

from __future__ import annotations

from mapfocus.backend.scripted import (
    HOME_ID,
    CameraSpec,
    Delivery,
    HomeArea,
    RadioModel,
    RangeSpec,
    RobotSpec,
    ScriptedRobot,
    ScriptedWorld,
    StepRecord,
)

__all__ = [
    "HOME_ID",
    "CameraSpec",
    "Delivery",
    "HomeArea",
    "RadioModel",
    "RangeSpec",
    "RobotSpec",
    "ScriptedRobot",
    "ScriptedWorld",
    "StepRecord",
]
