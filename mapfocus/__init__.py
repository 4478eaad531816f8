"""mapfocus: the Map Focus architecture for multi-robot systems.

The data flows as in Fig. 1 of the paper: sensor processors feed the
:class:`WorldModeler`, the only writer of the world model; a
:class:`MapFocuser`, an active entity of its own, filters the world model
into a :class:`FocusedMap` with a locality metric per object type (declared
in YAML rule files); the Selector and behaviours read only the focused map.

>>> import mapfocus as mf
>>> rules = mf.load_rules_text('''
... version: 1
... kind: rules
... focus: {metrics: {item: {radius: 1.5}, communication: everywhere}}
... ''')
>>> wm = mf.WorldModeler(types=rules.types)
>>> _ = wm.apply([mf.Insert(mf.WorldObject("i1", "item", mf.Point(1, 0))),
...               mf.Insert(mf.WorldObject("i2", "item", mf.Point(4, 0))),
...               mf.Insert(mf.WorldObject("m1", "communication", mf.EVERYWHERE))])
>>> focuser = mf.MapFocuser(wm.view, rules.focus, mf.RobotState("r1", mf.Point(0, 0)))
>>> _ = focuser.refocus()
>>> sorted(focuser.focused_map.ids())
['i1', 'm1']
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

from mapfocus.diagnostics import Diagnostic, Diagnostics, Mark
from mapfocus.errors import (
    ConfigError,
    DuplicateObjectError,
    GeometryError,
    HistoryTruncatedError,
    MapFocusError,
    ObjectNotFoundError,
    ReadOnlyError,
    RegistryError,
    UnknownTypeError,
)
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import FocusStats, MapFocuser, algorithm1, brute_force_focus
from mapfocus.focus.metrics import (
    DEFAULT_REGISTRY,
    Metric,
    MetricRegistry,
    Param,
    register_metric,
)
from mapfocus.lang.rules import RuleSet, check_rules, load_rules, load_rules_text
from mapfocus.lang.validate import ValidationReport, validate_paths
from mapfocus.model.focusedmap import FocusedMap, FocusEvent
from mapfocus.model.modeler import Delete, Insert, Op, SensorProcessor, Update, Upsert, WorldModeler
from mapfocus.model.objecttypes import AttributeSpec, MessageType, ObjectType, TypeRegistry
from mapfocus.model.robotstate import RobotState
from mapfocus.model.space import (
    EVERYWHERE,
    Everywhere,
    Location,
    Point,
    as_location,
    bearing,
    distance,
    distance2d,
    is_everywhere,
    within,
)
from mapfocus.model.worldmodel import Change, Snapshot, WorldModelView
from mapfocus.model.worldobject import WorldObject
from mapfocus.runtime import PeriodicEntity, RuntimeFaultError
from mapfocus.runtime.simulated import SimulatedRuntime
from mapfocus.runtime.threaded import ThreadedRuntime

try:
    __version__ = version("mapfocus")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = [
    "DEFAULT_REGISTRY", "EVERYWHERE", "AttributeSpec", "Change", "ConfigError", "Delete",
    "Diagnostic", "Diagnostics", "DuplicateObjectError", "Everywhere", "FocusConfig",
    "FocusEvent", "FocusStats", "FocusedMap", "GeometryError", "HistoryTruncatedError",
    "Insert", "Location", "MapFocusError", "MapFocuser", "Mark", "MessageType", "Metric",
    "MetricRegistry", "ObjectNotFoundError", "ObjectType", "Op", "Param", "PeriodicEntity",
    "Point", "ReadOnlyError", "RegistryError", "RobotState", "RuleSet", "RuntimeFaultError",
    "SensorProcessor", "SimulatedRuntime", "Snapshot", "ThreadedRuntime", "TypeRegistry",
    "UnknownTypeError", "Update", "Upsert", "ValidationReport", "WorldModelView", "WorldModeler",
    "WorldObject", "__version__", "algorithm1", "as_location", "bearing", "brute_force_focus",
    "check_rules", "distance", "distance2d", "is_everywhere", "load_rules", "load_rules_text",
    "register_metric", "validate_paths", "within",
]
