"""One registry shape for every kind of named primitive.

Actions, condition functions, locality metrics and object types are all
"a name the YAML may use, bound to something Python provides". Each kind
has a :class:`Registry`: entries by name, refused twice, listed sorted, and
filled from an entry-point group of its own so that a plugin package adds
primitives by being installed, never by changing a module global:

===================  =========================  =====================================
kind                 entry-point group          registry
===================  =========================  =====================================
actions              ``mapfocus.actions``       ``lang.manifests.ActionRegistry``
condition functions  ``mapfocus.conditions``    ``lang.conditions.FunctionRegistry``
metrics              ``mapfocus.metrics``       ``focus.metrics.MetricRegistry``
object types         ``mapfocus.types``         ``model.objecttypes.TypeRegistry``
===================  =========================  =====================================

An entry point names a callable that receives the registry of its kind and
registers what the plugin provides (``register(registry) -> None``). The
four registries travel together as one bundle,
:class:`mapfocus.lang.plugins.Plugins`.

The generic shape, on a registry of numbers:

>>> reg: Registry[int] = Registry("number")
>>> reg.add("one", 1)
1
>>> reg.add("one", 2)
Traceback (most recent call last):
...
mapfocus.errors.RegistryError: number 'one' is already registered
>>> reg.names(), "one" in reg, reg.get("one"), reg.find("two")
(['one'], True, 1, None)
>>> reg.get("onw")
Traceback (most recent call last):
...
mapfocus.errors.RegistryError: unknown number 'onw'; did you mean 'one'?

Each kind adds its own front door on top of :meth:`Registry.add` (a class
decorator for actions and metrics, a decorator with typed parameters for
condition functions, merging declarations for object types).

Installed plugins are loaded into a registry by :meth:`Registry.load_plugins`
(now) or :meth:`Registry.defer_plugins` (on first read, once: what the
default bundle does, so that ``import mapfocus`` never imports a plugin).
"""

from __future__ import annotations

import copy
from collections.abc import Iterator, Mapping
from importlib.metadata import EntryPoint, entry_points
from typing import ClassVar, Generic, Self, TypeVar

from mapfocus.diagnostics import did_you_mean
from mapfocus.errors import RegistryError

__all__ = ["ENTRY_POINT_GROUPS", "Registry", "load_entry_points"]

T = TypeVar("T")

ENTRY_POINT_GROUPS = {
    "actions": "mapfocus.actions",
    "conditions": "mapfocus.conditions",
    "metrics": "mapfocus.metrics",
    "types": "mapfocus.types",
}
"""The entry-point group of each kind of primitive."""


class Registry(Generic[T]):
    """Named entries of one kind.

    ``kind`` names one entry in messages ("action", "metric", ...);
    subclasses set :attr:`plugin_kind`, the key of their entry-point group
    in :data:`ENTRY_POINT_GROUPS`. Every read (:meth:`get`, :meth:`find`,
    :meth:`names`, ``in``, iteration, ``len``, :meth:`copy`) first loads the
    installed plugins if :meth:`defer_plugins` asked for it; :meth:`add`
    never does, so that a plugin's hook may register while it is loaded.
    """

    kind: str = "entry"
    #: The key of this kind's entry-point group (None: no plugins of its own).
    plugin_kind: ClassVar[str | None] = None
    # Class-level defaults, so that a subclass which keeps its entries
    # elsewhere (a dataclass field, see :meth:`_table`) needs no super().__init__.
    _plugins_pending: bool = False
    _plugins_failed: RegistryError | None = None

    def __init__(self, kind: str | None = None, entries: Mapping[str, T] | None = None) -> None:
        if kind is not None:
            self.kind = kind
        self._entries: dict[str, T] = dict(entries or {})

    def _table(self) -> dict[str, T]:
        """Where the entries live (a subclass may keep them in a field of its own)."""
        return self._entries

    # -- writing ---------------------------------------------------------------
    def add(self, name: str, entry: T) -> T:
        """Add ``entry`` under ``name`` (a name is registered once); returns ``entry``."""
        if not name:
            raise RegistryError(f"a {self.kind} needs a name")
        table = self._table()
        if name in table:
            raise RegistryError(f"{self.kind} '{name}' is already registered")
        table[name] = entry
        return entry

    # -- reading ---------------------------------------------------------------
    def get(self, name: str) -> T:
        """The entry named ``name``; :class:`RegistryError` (with a did-you-mean) if none."""
        found = self.find(name)
        if found is None:
            hint = did_you_mean(name, self.names())
            raise RegistryError(f"unknown {self.kind} '{name}'" + (f"; {hint}" if hint else ""))
        return found

    def find(self, name: str) -> T | None:
        """The entry named ``name``, or None."""
        self._ready()
        return self._table().get(name)

    def names(self) -> list[str]:
        """Every name, sorted."""
        self._ready()
        return sorted(self._table())

    def items(self) -> list[tuple[str, T]]:
        """``(name, entry)`` pairs, sorted by name."""
        self._ready()
        table = self._table()
        return [(name, table[name]) for name in sorted(table)]

    def __contains__(self, name: object) -> bool:
        self._ready()
        return name in self._table()

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        self._ready()
        return len(self._table())

    def copy(self) -> Self:
        """An independent registry of the same kind holding the same entries now
        (installed plugins included if they were due): registering into the
        copy leaves this one alone. (A subclass that overrides :meth:`_table`
        overrides this too.)"""
        self._ready()
        new = copy.copy(self)
        new._entries = dict(self._entries)
        new._plugins_pending = False
        return new

    # -- plugins ---------------------------------------------------------------
    def load_plugins(self) -> list[str]:
        """Load the installed plugins of this kind into this registry now; the
        names of the entry points loaded (see :func:`load_entry_points`)."""
        if self.plugin_kind is None:
            return []
        return load_entry_points(self.plugin_kind, self)

    def defer_plugins(self) -> Self:
        """Load the installed plugins on the first read instead of now; returns self.

        A plugin that fails makes every later read raise the same
        :class:`RegistryError` (naming it): a registry silently missing a
        plugin would report the plugin's primitives as unknown names instead.
        """
        self._plugins_pending = self.plugin_kind is not None
        return self

    def _ready(self) -> None:
        failed = self._plugins_failed
        if failed is not None:  # a new error each time, so tracebacks do not pile up
            raise RegistryError(str(failed)) from failed.__cause__
        if not self._plugins_pending:
            return
        self._plugins_pending = False  # before loading: a hook may read what it registered
        try:
            self.load_plugins()
        except RegistryError as exc:
            self._plugins_failed = exc
            raise


def _hook_name(ep: EntryPoint) -> str:
    return f"plugin entry point '{ep.name}' ({ep.value}) in group '{ep.group}'"


def load_entry_points(kind: str, registry: object) -> list[str]:
    """Call every installed entry point of ``kind``'s group with ``registry``;
    returns the names of the entry points loaded.

    They are loaded sorted by name (then by what they point to), so that the
    order of registration does not depend on the order of installation. A
    plugin that cannot be imported, is not callable, or raises (a name
    registered twice included) gives a :class:`RegistryError` naming it,
    never a bare traceback.
    """
    found = sorted(entry_points(group=ENTRY_POINT_GROUPS[kind]), key=_order)
    loaded = []
    for ep in found:
        try:
            hook = ep.load()
            hook(registry)
        except Exception as exc:  # a broken plugin: say which
            raise RegistryError(f"{_hook_name(ep)} failed: {type(exc).__name__}: {exc}") from exc
        loaded.append(ep.name)
    return loaded


def _order(ep: EntryPoint) -> tuple[str, str]:
    return ep.name, ep.value
