"""One registry shape for every kind of named primitive.

Actions, condition functions, locality metrics and object types are all
"a name the YAML may use, bound to something Python provides". Each kind
has a :class:`Registry`: entries by name, refused twice, listed sorted, and
filled from an entry-point group of its own so that a plugin package adds
primitives by being installed, never by changing a module global:

=====================  ==============================
kind                   entry-point group
=====================  ==============================
actions                ``mapfocus.actions``
condition functions    ``mapfocus.conditions``
metrics                ``mapfocus.metrics``
object types           ``mapfocus.types``
=====================  ==============================

An entry point names a callable that receives the registry of its kind and
registers what the plugin provides.

>>> reg: Registry[int] = Registry("numbers")
>>> reg.register("one", 1)
1
>>> reg.register("one", 2)
Traceback (most recent call last):
...
mapfocus.errors.RegistryError: numbers 'one' is already registered
>>> reg.names(), "one" in reg, reg.get("one")
(['one'], True, 1)
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from importlib.metadata import entry_points
from typing import Generic, TypeVar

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
    """Named entries of one kind; ``kind`` names it in error messages."""

    def __init__(self, kind: str, entries: dict[str, T] | None = None) -> None:
        self.kind = kind
        self._entries: dict[str, T] = dict(entries or {})

    def register(self, name: str, entry: T) -> T:
        """Add ``entry`` under ``name`` (a name is registered once); returns ``entry``."""
        if not name:
            raise RegistryError(f"a {self.kind} needs a name")
        if name in self._entries:
            raise RegistryError(f"{self.kind} '{name}' is already registered")
        self._entries[name] = entry
        return entry

    def get(self, name: str) -> T:
        try:
            return self._entries[name]
        except KeyError:
            raise RegistryError(f"unknown {self.kind} '{name}'") from None

    def find(self, name: str) -> T | None:
        """The entry named ``name``, or None."""
        return self._entries.get(name)

    def names(self) -> list[str]:
        return sorted(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self._entries)

    def copy(self) -> Registry[T]:
        return Registry(self.kind, self._entries)


def load_entry_points(kind: str, registry: object,
                      *, select: Callable[[str], bool] = lambda name: True) -> list[str]:
    """Call every installed entry point of ``kind``'s group with ``registry``;
    returns the names of the entry points loaded (sorted, so the order of
    registration does not depend on the order of installation)."""
    group = ENTRY_POINT_GROUPS[kind]
    loaded = []
    for ep in sorted(entry_points(group=group), key=lambda e: e.name):
        if not select(ep.name):
            continue
        try:
            hook = ep.load()
            hook(registry)
        except RegistryError:
            raise
        except Exception as exc:  # a broken plugin: say which, never a bare traceback
            raise RegistryError(f"plugin entry point '{ep.name}' in group '{group}' failed: "
                                f"{type(exc).__name__}: {exc}") from exc
        loaded.append(ep.name)
    return loaded
