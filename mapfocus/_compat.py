"""Old import paths, kept for one release with a DeprecationWarning.

Release 0.2 moved the flat modules into layer subpackages (``mapfocus.gs``
became :mod:`mapfocus.model.space`, ``mapfocus.rules``
:mod:`mapfocus.lang.rules`, ...) and renamed a few classes whose names
collided. Code written against 0.1 keeps working: importing an old module
path gives the new module itself (so ``isinstance`` and monkeypatching see
the same objects) and warns once per import, naming the new path.

>>> import warnings
>>> with warnings.catch_warnings(record=True) as caught:
...     warnings.simplefilter("always")
...     import mapfocus.gs as old
>>> import mapfocus.model.space as new
>>> old is new, caught[0].category.__name__
(True, 'DeprecationWarning')
>>> str(caught[0].message)
'mapfocus.gs is deprecated since 0.2 and will be removed in 0.3; import mapfocus.model.space'
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from collections.abc import Callable, Mapping, Sequence
from types import ModuleType
from typing import Any

__all__ = ["MOVED_MODULES", "deprecated_names", "install"]

MOVED_MODULES: Mapping[str, str] = {
    "mapfocus.gs": "mapfocus.model.space",
    "mapfocus.worldobject": "mapfocus.model.worldobject",
    "mapfocus.objecttypes": "mapfocus.model.objecttypes",
    "mapfocus.robotstate": "mapfocus.model.robotstate",
    "mapfocus.messages": "mapfocus.model.messages",
    "mapfocus.worldmodel": "mapfocus.model.worldmodel",
    "mapfocus.modeler": "mapfocus.model.modeler",
    "mapfocus.focusedmap": "mapfocus.model.focusedmap",
    "mapfocus.metrics": "mapfocus.focus.metrics",
    "mapfocus.focuser": "mapfocus.focus.focuser",
    "mapfocus.yamlsource": "mapfocus.lang.yamlsource",
    "mapfocus.schema": "mapfocus.lang.schema",
    "mapfocus.jsonschemas": "mapfocus.lang.jsonschemas",
    "mapfocus.rules": "mapfocus.lang.rules",
    "mapfocus.focusspec": "mapfocus.lang.focusspec",
    "mapfocus.behaviours": "mapfocus.lang.behaviourfiles",
    "mapfocus.selector": "mapfocus.lang.selector",
    "mapfocus.game": "mapfocus.lang.game",
    "mapfocus.scenario": "mapfocus.lang.scenario",
    "mapfocus.validate": "mapfocus.lang.validate",
    "mapfocus.conditions": "mapfocus.lang.conditions",
    "mapfocus.bt.spec": "mapfocus.lang.treespec",
    "mapfocus.adapter": "mapfocus.robot.adapter",
    "mapfocus.primitives": "mapfocus.robot.actions",
    "mapfocus.coop": "mapfocus.robot.coop",
    # The Python handshake is now only the reference of the YAML protocol.
    "mapfocus.protocol": "mapfocus.testing.handshake",
    "mapfocus.avoidance": "mapfocus.robot.avoidance",
    "mapfocus.compiler": "mapfocus.robot.compiler",
    "mapfocus.team": "mapfocus.robot.team",
    "mapfocus.backend": "mapfocus.sim.kinematic",
    "mapfocus.backend.scripted": "mapfocus.sim.kinematic",
    "mapfocus.demo": "mapfocus.sim.demo",
    "mapfocus.run": "mapfocus.sim.run",
    "mapfocus.graphs": "mapfocus.viz.graphs",
    "mapfocus.draw": "mapfocus.viz.graphdraw",
    "mapfocus.pictures": "mapfocus.viz.arena",
    "mapfocus.plots": "mapfocus.experiments.figures",
    "mapfocus.experiment": "mapfocus.experiments.sweep",
    "mapfocus.bundle": "mapfocus.experiments.bundle",
    "mapfocus.store": "mapfocus.experiments.store",
    "mapfocus.stats": "mapfocus.experiments.stats",
    "mapfocus.report": "mapfocus.experiments.report",
    "mapfocus.reproduce": "mapfocus.experiments.reproduce",
}
"""Each 0.1 module path and the module that replaced it.

``mapfocus.focus`` is not listed: it is now the focus *package*, which
still exports what the old module did (``FocusConfig``)."""


def _warn(old: str, new: str, *, stacklevel: int) -> None:
    warnings.warn(f"{old} is deprecated since 0.2 and will be removed in 0.3; import {new}",
                  DeprecationWarning, stacklevel=stacklevel)


class _AliasLoader(importlib.abc.Loader):
    """Loads an old path as the module that replaced it (the same object)."""

    def __init__(self, new: str) -> None:
        self.new = new

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        _warn(spec.name, self.new, stacklevel=4)
        return importlib.import_module(self.new)

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run: the new module ran when it was imported."""


class _AliasFinder(importlib.abc.MetaPathFinder):
    """Finds the old module paths of :data:`MOVED_MODULES`, and only those."""

    def find_spec(self, fullname: str, path: Sequence[str] | None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        new = MOVED_MODULES.get(fullname)
        if new is None:
            return None
        is_package = any(name.startswith(fullname + ".") for name in MOVED_MODULES)
        return importlib.machinery.ModuleSpec(fullname, _AliasLoader(new), is_package=is_package)


def install() -> None:
    """Put the finder of old paths on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _AliasFinder) for f in sys.meta_path):
        sys.meta_path.append(_AliasFinder())


def deprecated_names(module: str, renamed: Mapping[str, str],
                     namespace: Mapping[str, Any]) -> Callable[[str], Any]:
    """A module ``__getattr__`` that serves each old name of ``renamed`` (old ->
    new) from ``namespace`` with a DeprecationWarning, and refuses the rest."""

    def module_getattr(name: str) -> Any:
        new = renamed.get(name)
        if new is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        _warn(f"{module}.{name}", f"{module}.{new}", stacklevel=3)
        return namespace[new]

    return module_getattr
