"""One exception hierarchy for the whole library.

Every error mapfocus raises on purpose derives from :class:`MapFocusError`, so
that callers can catch the library's errors without catching their own bugs::

    >>> import mapfocus
    >>> try:
    ...     mapfocus.EVERYWHERE.coords
    ... except mapfocus.MapFocusError as exc:
    ...     print(type(exc).__name__)
    GeometryError
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mapfocus.diagnostics import Diagnostic

__all__ = [
    "ConfigError",
    "DuplicateObjectError",
    "GeometryError",
    "HistoryTruncatedError",
    "MapFocusError",
    "ObjectNotFoundError",
    "ReadOnlyError",
    "RegistryError",
    "UnknownTypeError",
    "WriteConflictError",
]


class MapFocusError(Exception):
    """Base class of every error raised by mapfocus."""


class GeometryError(MapFocusError, ValueError):
    """A geometric operation that has no answer, e.g. coordinates of EveryWhere."""


class ReadOnlyError(MapFocusError, TypeError):
    """A reader tried to modify the world model or a snapshot of it.

    Only the :class:`~mapfocus.model.modeler.WorldModeler` writes the world model
    (section 3.1 of the paper); every other module holds read-only views.
    """


class ObjectNotFoundError(MapFocusError, KeyError):
    """An operation named an object id that is not in the world model."""


class DuplicateObjectError(MapFocusError):
    """An insert named an object id that is already in the world model."""


class UnknownTypeError(MapFocusError):
    """An object, attribute or message names a type that was never declared."""


class WriteConflictError(MapFocusError):
    """A compare-and-set found the object changed since it was read: nothing
    of the batch was written; interpret the reading again against a new snapshot."""


class HistoryTruncatedError(MapFocusError):
    """A reader asked for changes older than the change log still holds.

    The reader must resynchronise from a full snapshot.
    """


class RegistryError(MapFocusError):
    """A primitive (metric, action, condition) is registered twice or badly."""


class ConfigError(MapFocusError):
    """A configuration document is invalid; ``diagnostics`` says where and why."""

    def __init__(self, diagnostics: Sequence[Diagnostic]) -> None:
        self.diagnostics = list(diagnostics)
        super().__init__("\n".join(d.format() for d in self.diagnostics) or "invalid config")
