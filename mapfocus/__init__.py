"""mapfocus: the Map Focus architecture for multi-robot systems.

The data flows as in Fig. 1 of the paper: sensor processors feed the
:class:`WorldModeler`, the only writer of the world model; a
:class:`MapFocuser`, an active entity of its own, filters the world model
into a :class:`FocusedMap` with a locality metric per object type (declared
in YAML rule files); the Selector and behaviours read only the focused map.

The package is split by layer, each importing only the ones below it
(``lint-imports`` checks it): :mod:`mapfocus.model` (GS, world objects,
world model, World Modeler, focused map), :mod:`mapfocus.focus` (metrics,
Map Focuser), :mod:`mapfocus.runtime`, :mod:`mapfocus.lang` (YAML rule,
behaviour and scenario files, conditions, the Selector), :mod:`mapfocus.bt`,
:mod:`mapfocus.robot` (actions, protocols, the compiled robot, teams),
:mod:`mapfocus.sim`, :mod:`mapfocus.viz`, :mod:`mapfocus.experiments`,
:mod:`mapfocus.bench` and the CLI. ``import mapfocus`` loads the model and
focus half only; every other name below loads its layer on first use, so a
script that only checks files never imports py_trees.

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

import importlib
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

from mapfocus import _compat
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
    WriteConflictError,
)
from mapfocus.focus.config import FocusConfig
from mapfocus.focus.focuser import FocusStats, MapFocuser
from mapfocus.focus.metrics import (
    DEFAULT_REGISTRY,
    Metric,
    MetricRegistry,
    Param,
    register_metric,
)
from mapfocus.model.focusedmap import FocusedMap, FocusEvent
from mapfocus.model.modeler import (
    CompareAndSet,
    Delete,
    Insert,
    Op,
    SensorProcessor,
    Update,
    Upsert,
    WorldModeler,
)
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

_compat.install()  # the 0.1 module paths, with a DeprecationWarning

try:
    __version__ = version("mapfocus")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

# The behaviour half: name -> module, imported on first use (PEP 562).
_LAZY = {
    # runtimes
    "PeriodicEntity": "mapfocus.runtime", "RuntimeFaultError": "mapfocus.runtime",
    "SimulatedRuntime": "mapfocus.runtime", "ThreadedRuntime": "mapfocus.runtime",
    # the language: rule, behaviour and scenario files, conditions, the Selector
    "RuleSet": "mapfocus.lang.rules", "check_rules": "mapfocus.lang.rules",
    "load_rules": "mapfocus.lang.rules", "load_rules_text": "mapfocus.lang.rules",
    "ValidationReport": "mapfocus.lang.validate", "validate_paths": "mapfocus.lang.validate",
    "Scenario": "mapfocus.lang.scenario", "check_scenario": "mapfocus.lang.scenario",
    "load_scenario": "mapfocus.lang.scenario", "load_scenario_text": "mapfocus.lang.scenario",
    "compile_condition": "mapfocus.lang.conditions",
    "SelectorFSA": "mapfocus.lang.selector", "Decision": "mapfocus.lang.selector",
    "ActionManifest": "mapfocus.lang.manifests", "ActionRegistry": "mapfocus.lang.manifests",
    "DEFAULT_ACTIONS": "mapfocus.lang.manifests", "Plugins": "mapfocus.lang.plugins",
    "Registry": "mapfocus.registry",
    # robots: actions, compiled brains, teams
    "Action": "mapfocus.robot.actions", "RobotContext": "mapfocus.robot.actions",
    "RobotAdapter": "mapfocus.robot.adapter",
    "RobotBrain": "mapfocus.robot.compiler", "compile_robot": "mapfocus.robot.compiler",
    "Team": "mapfocus.robot.team",
}

if TYPE_CHECKING:
    from mapfocus.lang.conditions import compile_condition
    from mapfocus.lang.manifests import DEFAULT_ACTIONS, ActionManifest, ActionRegistry
    from mapfocus.lang.plugins import Plugins
    from mapfocus.lang.rules import RuleSet, check_rules, load_rules, load_rules_text
    from mapfocus.lang.scenario import (
        Scenario,
        check_scenario,
        load_scenario,
        load_scenario_text,
    )
    from mapfocus.lang.selector import Decision, SelectorFSA
    from mapfocus.lang.validate import ValidationReport, validate_paths
    from mapfocus.registry import Registry
    from mapfocus.robot.actions import Action, RobotContext
    from mapfocus.robot.adapter import RobotAdapter
    from mapfocus.robot.compiler import RobotBrain, compile_robot
    from mapfocus.robot.team import Team
    from mapfocus.runtime import (
        PeriodicEntity,
        RuntimeFaultError,
        SimulatedRuntime,
        ThreadedRuntime,
    )


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'mapfocus' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once loaded, a plain global
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "DEFAULT_ACTIONS", "DEFAULT_REGISTRY", "EVERYWHERE", "Action", "ActionManifest",
    "ActionRegistry", "AttributeSpec", "Change", "CompareAndSet", "ConfigError", "Decision",
    "Delete",
    "Diagnostic", "Diagnostics", "DuplicateObjectError", "Everywhere", "FocusConfig",
    "FocusEvent", "FocusStats", "FocusedMap", "GeometryError", "HistoryTruncatedError",
    "Insert", "Location", "MapFocusError", "MapFocuser", "Mark", "MessageType", "Metric",
    "MetricRegistry", "ObjectNotFoundError", "ObjectType", "Op", "Param", "PeriodicEntity",
    "Plugins",
    "Point", "ReadOnlyError", "Registry", "RegistryError", "RobotAdapter", "RobotBrain",
    "RobotContext", "RobotState", "RuleSet", "RuntimeFaultError", "Scenario", "SelectorFSA",
    "SensorProcessor", "SimulatedRuntime", "Snapshot", "Team", "ThreadedRuntime",
    "TypeRegistry", "UnknownTypeError", "Update", "Upsert", "ValidationReport",
    "WorldModelView", "WorldModeler", "WorldObject", "WriteConflictError", "__version__",
    "as_location", "bearing",
    "check_rules", "check_scenario", "compile_condition", "compile_robot", "distance",
    "distance2d", "is_everywhere", "load_rules", "load_rules_text", "load_scenario",
    "load_scenario_text", "register_metric", "validate_paths", "within",
]
