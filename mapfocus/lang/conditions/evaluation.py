"""What a condition reads when it runs, and what it charges for it.

A compiled condition reads a :class:`ConditionView` -- the robot's state,
the focused map's objects by type, parameters and blackboard variables --
and charges its work to an optional :class:`WorkCounter`. One evaluation
wraps both in a :class:`Ctx`, which the compiled closures (:data:`Fn`)
receive as their first argument::

    >>> from mapfocus.model.space import Point
    >>> view = MapView([WorldObject("i1", "item", Point(1, 2))], RobotState("r1"))
    >>> ctx = Ctx(view, WorkCounter())
    >>> ctx.mx, ctx.my, [o.id for o in ctx.view.objects("item")]
    (0.0, 0.0, ['i1'])
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Protocol, TypeAlias

from mapfocus.lang.conditions.values import as_num_nn
from mapfocus.model.robotstate import RobotState
from mapfocus.model.worldobject import WorldObject

__all__ = ["ConditionView", "Ctx", "Fn", "MapView", "OneObjectView", "WorkCounter"]

_NO_VALUES: Mapping[str, Any] = MappingProxyType({})


class Ctx:
    """What one evaluation reads, with my position normalised once, not per object.

    ``with_state=False`` (a condition that reads nothing of my state, see
    :attr:`~mapfocus.lang.conditions.compiler.Compiler.reads_state`) skips
    reading the view's state: then ``state``, ``mx``, ``my`` and ``time``
    stay unset, so that a closure reading them would fail loudly rather than
    read a made-up value.
    """

    __slots__ = ("counter", "mx", "my", "state", "time", "view")

    def __init__(self, view: ConditionView, counter: WorkCounter | None,
                 with_state: bool = True) -> None:
        self.view, self.counter = view, counter
        if with_state:
            state = self.state = view.state
            pose = state.pose
            # as_num_nn returns a float as it is: test the common case inline
            # (one evaluation per leaf per tick) and call it only otherwise.
            x, y, t = pose.x, pose.y, state.time
            self.mx = x if type(x) is float else as_num_nn(x)
            self.my = y if type(y) is float else as_num_nn(y)
            self.time = t if type(t) is float else as_num_nn(t)


#: A compiled closure: ``fn(ctx, object, outer_object)``, the candidate objects
#: of the innermost ``where`` and of the one around it (None outside them).
Fn: TypeAlias = Callable[[Ctx, Any, Any], Any]


@dataclass
class WorkCounter:
    """Work charged by evaluations: ``conditions`` evaluated and candidate
    ``objects`` examined by quantifiers (see "Work counting" in
    :mod:`mapfocus.lang.conditions`)."""

    conditions: int = 0
    objects: int = 0


class ConditionView(Protocol):
    """What a condition reads. A view must not raise: unknown names read as None.

    ``objects(type_name)`` is the focused map's objects of that type, in a
    deterministic order (quantifiers that stop early depend on it).
    """

    @property
    def state(self) -> RobotState: ...

    def objects(self, type_name: str) -> Sequence[WorldObject]: ...

    def param(self, name: str) -> Any: ...

    def variable(self, name: str) -> Any: ...

    def message(self, name: str) -> Any:
        """A field of the message a protocol's transition received (``msg.``)."""


class MapView:
    """A :class:`ConditionView` over a collection of objects (e.g. a
    :class:`~mapfocus.model.focusedmap.FocusedMap`), each type's objects sorted by id.

    >>> from mapfocus.model.space import Point
    >>> v = MapView([WorldObject("b", "item", Point(0, 0)), WorldObject("a", "item")],
    ...             RobotState("r1"), params={"radius": 0.5})
    >>> [o.id for o in v.objects("item")], v.objects("robot"), v.param("radius"), v.variable("x")
    (['a', 'b'], (), 0.5, None)
    """

    def __init__(self, objects: Iterable[WorldObject], state: RobotState,
                 params: Mapping[str, Any] = _NO_VALUES,
                 variables: Mapping[str, Any] = _NO_VALUES) -> None:
        by_type: dict[str, list[WorldObject]] = {}
        for obj in sorted(objects, key=lambda o: str(o.id)):
            by_type.setdefault(obj.type, []).append(obj)
        self._by_type = {t: tuple(objs) for t, objs in by_type.items()}
        self._state = state
        self._params, self._variables = dict(params), dict(variables)

    @property
    def state(self) -> RobotState:
        return self._state

    def objects(self, type_name: str) -> Sequence[WorldObject]:
        return self._by_type.get(type_name, ())

    def param(self, name: str) -> Any:
        return self._params.get(name)

    def variable(self, name: str) -> Any:
        return self._variables.get(name)

    def message(self, name: str) -> Any:
        return None  # only a protocol's view holds a message


class OneObjectView:
    """:class:`MapView` of one object, no parameters and no variables, made
    without MapView's sorting and dictionaries: what the Selector's game
    tests each option and each player with (``where``, ``players``), many
    times per decision.

    It reads exactly as ``MapView([obj], state)`` does: ``objects`` gives
    ``(obj,)`` for the object's type and ``()`` for any other, and every
    parameter, variable and message field reads as None.

    >>> from mapfocus.model.space import Point
    >>> v = OneObjectView(WorldObject("a", "item", Point(0, 0)), RobotState("r1"))
    >>> [o.id for o in v.objects("item")], v.objects("robot"), v.param("p"), v.state.robot_id
    (['a'], (), None, 'r1')
    """

    __slots__ = ("_objs", "_state", "_type")

    def __init__(self, obj: WorldObject, state: RobotState) -> None:
        self._objs, self._type, self._state = (obj,), obj.type, state

    @property
    def state(self) -> RobotState:
        return self._state

    def objects(self, type_name: str) -> Sequence[WorldObject]:
        return self._objs if type_name == self._type else ()

    def param(self, name: str) -> Any:
        return None

    def variable(self, name: str) -> Any:
        return None

    def message(self, name: str) -> Any:
        return None
