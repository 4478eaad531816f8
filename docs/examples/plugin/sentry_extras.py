"""An example mapfocus plugin: the action ``back_off`` and the condition function ``between``.

mapfocus finds the two hooks below through the entry points in
``pyproject.toml`` and calls each with the registry of its kind; a hook
registers what the plugin provides. Without installing the package, call
the hooks on a bundle of your own (see docs/authoring.md, section 8)::

    from mapfocus.lang.plugins import Plugins
    plugins = Plugins.builtin()
    register_actions(plugins.actions)
    register_conditions(plugins.conditions)
"""

from __future__ import annotations

from py_trees.common import Status

from mapfocus.focus.metrics import Param
from mapfocus.lang.conditions import FunctionRegistry
from mapfocus.lang.manifests import ActionRegistry
from mapfocus.model.space import Point, distance2d
from mapfocus.robot.actions import Action

__all__ = ["BackOff", "between", "register_actions", "register_conditions"]


class BackOff(Action):
    """Move straight away from the nearest focused object of ``type`` until it
    is at least ``distance`` away; SUCCESS then, and at once when none is in view."""

    # What behaviour files name, and the typed parameters they are checked against.
    primitive = "back_off"
    params = {
        "type": Param("type", doc="object type to back off from"),
        "distance": Param("float", 1.0, min=0.0, doc="m"),
        "speed": Param("float", 0.3, min=0.0, doc="m/s"),
    }

    def configure(self, *, type: str, distance: float = 1.0, speed: float = 0.3) -> None:
        self.type, self.distance, self.speed = type, distance, speed

    def update(self) -> Status:
        pose = self.ctx.state().pose
        seen = [o for o in self.ctx.focused_map.of_type(self.type)
                if isinstance(o.location, Point)]
        if not seen:
            self.ctx.adapter.drive(0.0, 0.0)
            return Status.SUCCESS
        # Ties broken by id, so that a run does not depend on the map's order.
        nearest = min(seen, key=lambda o: (distance2d(o.location, pose), o.id))
        where = nearest.location
        assert isinstance(where, Point)
        d = distance2d(where, pose)
        if d >= self.distance:
            self.ctx.adapter.drive(0.0, 0.0)
            return Status.SUCCESS
        if d == 0.0:  # on top of it: any way out will do
            self.ctx.adapter.drive(self.speed, 0.0)
        else:
            self.ctx.adapter.drive((pose.x - where.x) / d * self.speed,
                                   (pose.y - where.y) / d * self.speed)
        return Status.RUNNING


def between(x: float, lo: float, hi: float) -> bool:
    """True when lo <= x <= hi, e.g. between(distance, 1.0, 3.0)."""
    return lo <= x <= hi


def register_actions(actions: ActionRegistry) -> None:
    """The ``mapfocus.actions`` hook: the class's ``primitive``, ``params`` and
    docstring become the action's manifest."""
    actions.register(BackOff)


def register_conditions(functions: FunctionRegistry) -> None:
    """The ``mapfocus.conditions`` hook: a function with the kinds of its
    parameters and of its result, so that conditions calling it are type-checked."""
    functions.register("between", params=("number", "number", "number"),
                       returns="bool")(between)

