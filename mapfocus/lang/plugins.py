"""The four registries that files are checked against, passed as one bundle.

A rule, behaviour or scenario file may name four kinds of primitive, each
held by a :class:`~mapfocus.registry.Registry` of its own:

* ``actions`` -- the action leaves of the behaviours
  (:class:`~mapfocus.lang.manifests.ActionRegistry`);
* ``conditions`` -- the functions conditions may call
  (:class:`~mapfocus.lang.conditions.FunctionRegistry`);
* ``metrics`` -- the locality metrics of ``focus:``
  (:class:`~mapfocus.focus.metrics.MetricRegistry`);
* ``types`` -- the object and message types every file starts from, merged
  with the file's own ``types:`` (:class:`~mapfocus.model.objecttypes.TypeRegistry`).

:class:`Plugins` holds one of each and is what the loaders take, as one
keyword: :func:`~mapfocus.lang.rules.load_rules`, :func:`~mapfocus.lang.rules.check_rules`,
:func:`~mapfocus.lang.rules.load_rules_text`, :func:`~mapfocus.lang.validate.validate_paths`,
:func:`~mapfocus.lang.scenario.load_scenario`, :func:`~mapfocus.lang.scenario.check_scenario`,
:func:`~mapfocus.robot.compiler.compile_robot` and :meth:`~mapfocus.robot.team.Team.build`
all accept ``plugins=``. Left out, it is :meth:`Plugins.default`: the built-ins
and every installed plugin package (the ``mapfocus.actions``,
``mapfocus.conditions``, ``mapfocus.metrics`` and ``mapfocus.types``
entry-point groups), loaded once, on first use, in sorted order.

To add primitives from Python without installing anything, start from the
built-ins and register into the bundle's registries; the process-wide
default stays as it was:

>>> from mapfocus.lang.rules import load_rules_text
>>> plugins = Plugins.builtin()
>>> @plugins.conditions.register("between", params=("number",) * 3, returns="bool")
... def between(x, lo, hi):
...     "True when lo <= x <= hi."
...     return lo <= x <= hi
>>> rules = load_rules_text('''
... version: 1
... kind: rules
... conditions:
...   mid_range: "any robot where between(distance, 1.0, 3.0)"
... ''', plugins=plugins)
>>> sorted(rules.conditions), "between" in Plugins.default().conditions
(['mid_range'], False)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from functools import cache

from mapfocus.focus.metrics import DEFAULT_REGISTRY, MetricRegistry
from mapfocus.lang.conditions.functions import (
    BUILTIN_FUNCTIONS,
    DEFAULT_FUNCTIONS,
    FunctionRegistry,
)
from mapfocus.lang.manifests import DEFAULT_ACTIONS, ActionRegistry
from mapfocus.lang.typespec import builtin_types
from mapfocus.model.objecttypes import TypeRegistry

__all__ = ["Plugins", "bundle"]


def _builtin_types() -> TypeRegistry:
    return builtin_types().copy()


@dataclass(frozen=True, eq=False)
class Plugins:
    """One registry of each kind: what files may name.

    ``Plugins()`` (or :meth:`builtin`) is a fresh bundle of the built-ins
    only, each registry its own copy, ready to register into;
    ``Plugins(actions=mine)`` replaces one kind and keeps the built-ins of
    the others. The bundle is frozen (which registries it holds is fixed);
    the registries themselves are not.
    """

    actions: ActionRegistry = field(default_factory=ActionRegistry.with_builtins)
    conditions: FunctionRegistry = field(default_factory=BUILTIN_FUNCTIONS.copy)
    metrics: MetricRegistry = field(default_factory=MetricRegistry.with_builtins)
    types: TypeRegistry = field(default_factory=_builtin_types)

    @classmethod
    def default(cls) -> Plugins:
        """The process-wide bundle: the built-ins and the installed plugins.

        The same bundle every call. Its registries are the modules' defaults
        (``DEFAULT_ACTIONS``, ``DEFAULT_FUNCTIONS``, ``DEFAULT_REGISTRY``, and
        the built-in types), which load the installed plugins on their first
        read; a plugin that fails to load raises a
        :class:`~mapfocus.errors.RegistryError` naming it.
        """
        return _default()

    @classmethod
    def builtin(cls) -> Plugins:
        """A new bundle of the built-ins only, whatever is installed (for
        tests, and as the start of a bundle of your own)."""
        return cls()

    def copy(self) -> Plugins:
        """A bundle of copies of these registries (installed plugins included
        if they were due): registering into the copy leaves this one alone."""
        return Plugins(self.actions.copy(), self.conditions.copy(), self.metrics.copy(),
                       self.types.copy())

    def replace(self, *, actions: ActionRegistry | None = None,
                conditions: FunctionRegistry | None = None,
                metrics: MetricRegistry | None = None,
                types: TypeRegistry | None = None) -> Plugins:
        """This bundle with the registries given replaced (the others shared)."""
        # `is None`, never `or`: an empty registry is falsy, like any empty container.
        return Plugins(self.actions if actions is None else actions,
                       self.conditions if conditions is None else conditions,
                       self.metrics if metrics is None else metrics,
                       self.types if types is None else types)


@cache
def _default() -> Plugins:
    return Plugins(DEFAULT_ACTIONS, DEFAULT_FUNCTIONS, DEFAULT_REGISTRY,
                   _builtin_types().defer_plugins())


def bundle(plugins: Plugins | None, *, caller: str, registry: MetricRegistry | None = None,
           actions: ActionRegistry | None = None) -> Plugins:
    """The bundle a loader uses: ``plugins`` (None: :meth:`Plugins.default`)
    with the single registries of the 0.1 keywords folded in.

    ``registry=`` (the metrics) and ``actions=`` still work for one release,
    with a :class:`DeprecationWarning` that names ``caller``, the public
    function they were passed to.

    >>> import warnings
    >>> mine = MetricRegistry()
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     chosen = bundle(None, caller="load_rules", registry=mine)
    >>> chosen.metrics is mine, chosen.actions is Plugins.default().actions
    (True, True)
    >>> for part in str(caught[0].message).split("; "):
    ...     print(part)
    load_rules(registry=...) is deprecated since 0.2 and will be removed in 0.3
    pass plugins=Plugins.default().replace(metrics=...)
    """
    chosen = Plugins.default() if plugins is None else plugins
    if registry is not None:
        _deprecated(caller, "registry", "metrics")
        chosen = chosen.replace(metrics=registry)
    if actions is not None:
        _deprecated(caller, "actions", "actions")
        chosen = chosen.replace(actions=actions)
    return chosen


def _deprecated(caller: str, keyword: str, kind: str) -> None:
    # stacklevel 4: past this function, bundle() and the public function, at its caller.
    warnings.warn(f"{caller}({keyword}=...) is deprecated since 0.2 and will be removed in 0.3; "
                  f"pass plugins=Plugins.default().replace({kind}=...)", DeprecationWarning,
                  stacklevel=4)
