"""Focus configuration: which metric decides locality for each object type.

A :class:`FocusConfig` maps object types to :class:`~mapfocus.focus.metrics.Metric` s
and carries the two knobs of the paper's experiments:

* ``enabled=False`` switches focus off: IsLocal is always true and nothing
  else changes (section 4.5, the control condition);
* ``strength`` ``s`` in [0, 1] tunes it (Fig. 3): ``s = 1`` is the metrics as
  declared, ``s = 0`` is exactly focus off, and in between every radius, range
  and TTL ``b`` becomes ``b / s`` and every field-of-view half-angle ``h``
  becomes ``pi - s * (pi - h)`` (see :mod:`mapfocus.focus.metrics`); everywhere,
  addressed-to-me, partner, held-item and behaviour metrics are untouched.
  Note that at ``s -> 0+`` those relational metrics still filter, so the
  limit is not focus off: ``s = 0`` is defined to be focus off.

Types with no declared metric use ``default`` (``everywhere`` unless set):
an object type the rules forgot is kept, not silently dropped.

>>> from mapfocus.model.space import Point
>>> from mapfocus.focus.metrics import Radius
>>> from mapfocus.model.robotstate import RobotState
>>> from mapfocus.model.worldobject import WorldObject
>>> cfg = FocusConfig({"item": Radius(1.5)})
>>> far = WorldObject("i9", "item", Point(3, 0))
>>> me = RobotState("r1", Point(0, 0))
>>> cfg.is_local(far, me), cfg.with_strength(0.5).is_local(far, me)
(False, True)
>>> cfg.switched_off().is_local(far, me)
True
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from mapfocus.errors import MapFocusError
from mapfocus.focus.metrics import NO_CONTEXT, Always, EverywhereMetric, FocusContext, Metric
from mapfocus.model.robotstate import RobotState
from mapfocus.model.worldobject import WorldObject

__all__ = ["FocusConfig"]

_ALWAYS = Always()


@dataclass(frozen=True)
class FocusConfig:
    """Per-type locality metrics plus the on/off switch and focus strength."""

    metrics: Mapping[str, Metric] = field(default_factory=dict)
    default: Metric = field(default_factory=EverywhereMetric)
    enabled: bool = True
    strength: float = 1.0
    #: Types that focus never filters (IsLocal always true for them): the
    #: ablation that switches off one mechanism of focus at a time.
    exempt: frozenset[str] = frozenset()
    _effective: dict[str, Metric] = field(default_factory=dict, init=False, repr=False,
                                          compare=False)

    def __post_init__(self) -> None:
        if not 0.0 <= self.strength <= 1.0:
            raise MapFocusError(f"focus strength must be in [0, 1], got {self.strength}")

    @property
    def off(self) -> bool:
        """True when IsLocal is always true (switched off, or strength 0)."""
        return not self.enabled or self.strength == 0.0

    def metric_for(self, type_name: str) -> Metric:
        """The metric in force for ``type_name`` (after strength, on/off)."""
        if self.off or type_name in self.exempt:
            return _ALWAYS
        cached = self._effective.get(type_name)
        if cached is None:
            declared = self.metrics.get(type_name, self.default)
            cached = declared if self.strength == 1.0 else declared.scaled(self.strength)
            self._effective[type_name] = cached
        return cached

    def is_local(
        self, obj: WorldObject, state: RobotState, ctx: FocusContext = NO_CONTEXT
    ) -> bool:
        """IsLocal(obj, CurrentState) for one object: the reference semantics."""
        return self.metric_for(obj.type).local(obj, state, ctx)

    def with_strength(self, strength: float) -> FocusConfig:
        return FocusConfig(self.metrics, self.default, self.enabled, strength, self.exempt)

    def switched_off(self) -> FocusConfig:
        return FocusConfig(self.metrics, self.default, False, self.strength, self.exempt)

    def switched_on(self) -> FocusConfig:
        return FocusConfig(self.metrics, self.default, True, self.strength, self.exempt)

    def exempting(self, types: frozenset[str]) -> FocusConfig:
        """The same focus, except that objects of ``types`` are always local."""
        return FocusConfig(self.metrics, self.default, self.enabled, self.strength,
                           frozenset(types))
