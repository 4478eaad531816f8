"""Declared object types and message types (the ``types:`` and ``messages:``
sections that rule files share).

A :class:`TypeRegistry` knows, for every object type, its attributes and
their value types, and where its objects may be located (at a point, at
EVERYWHERE, or either). Later checks use it to say "unknown attribute" with a
file position, and the World Modeler uses it to refuse malformed objects.

The six types of the paper's case study are declared in
``mapfocus/data/builtin_types.yaml`` and read by the rule language
(:func:`mapfocus.lang.typespec.builtin_types`); rule files add their own types,
and may add attributes to existing ones.

>>> from mapfocus.model.space import Point
>>> from mapfocus.model.worldobject import WorldObject
>>> reg = TypeRegistry()
>>> reg.add_object_type(ObjectType("item", {"colour": AttributeSpec("colour", "str")}))
>>> sorted(reg.object_types)
['item']
>>> reg.problems(WorldObject("i1", "item", Point(1, 2), {"colr": "red"}))
["type 'item' has no attribute 'colr'"]
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, Self

from mapfocus.model.messages import Becomes, Intention, SupportStep
from mapfocus.model.space import EVERYWHERE, Everywhere
from mapfocus.model.worldobject import WorldObject
from mapfocus.registry import Registry

__all__ = [
    "ATTR_KINDS",
    "PLACEMENTS",
    "AttrKind",
    "AttributeSpec",
    "MessageType",
    "ObjectType",
    "Placement",
    "TypeRegistry",
    "value_matches",
]

AttrKind = Literal["str", "int", "float", "bool", "id", "point", "any"]
Placement = Literal["point", "everywhere", "any"]

ATTR_KINDS: tuple[AttrKind, ...] = ("str", "int", "float", "bool", "id", "point", "any")
PLACEMENTS: tuple[Placement, ...] = ("point", "everywhere", "any")


def value_matches(kind: AttrKind, value: Any) -> bool:
    """True when ``value`` is acceptable for an attribute of ``kind``.

    ``id`` is an object or robot id (a string); ``point`` a 2- or 3-tuple of
    finite numbers; ``None`` is accepted for every kind (attribute unset).

    >>> value_matches("float", 1), value_matches("float", True), value_matches("id", "r2")
    (True, False, True)
    """
    if value is None or kind == "any":
        return True
    if kind in ("str", "id"):
        return isinstance(value, str)
    if kind == "bool":
        return isinstance(value, bool)
    if kind == "int":
        return isinstance(value, int) and not isinstance(value, bool)
    if kind == "float":
        return isinstance(value, int | float) and not isinstance(value, bool)
    if kind == "point":
        return (
            isinstance(value, tuple | list)
            and len(value) in (2, 3)
            and all(isinstance(c, int | float) and math.isfinite(c) for c in value)
        )
    return False


#: Per kind, the classes whose every instance :func:`value_matches` accepts
#: whatever the value (``None`` too); a value of another class goes to
#: :func:`value_matches` itself. ``point`` depends on the value (finite
#: coordinates), ``any`` is accepted before the lookup.
_ALWAYS: dict[str, frozenset[type]] = {
    "str": frozenset({str, type(None)}),
    "id": frozenset({str, type(None)}),
    "bool": frozenset({bool, type(None)}),
    "int": frozenset({int, type(None)}),
    "float": frozenset({float, int, type(None)}),
    "point": frozenset({type(None)}),
    "any": frozenset(),
}


@dataclass(frozen=True)
class AttributeSpec:
    """One declared attribute: its value kind and documentation."""

    name: str
    kind: AttrKind = "any"
    doc: str = ""


@dataclass(frozen=True)
class ObjectType:
    """A declared object type."""

    name: str
    attributes: Mapping[str, AttributeSpec] = field(default_factory=dict)
    placement: Placement = "any"
    doc: str = ""


@dataclass(frozen=True)
class MessageType:
    """A declared message type with its fields; ``support`` says what it does
    in the carry rule, ``intention`` what it tells of its sender's intention; ``becomes``
    what else the receiver's World Modeler makes of one (an item report: the
    item)."""

    name: str
    fields: Mapping[str, AttributeSpec] = field(default_factory=dict)
    doc: str = ""
    support: SupportStep | None = None
    intention: Intention | None = None
    becomes: Becomes | None = None


@dataclass
class TypeRegistry(Registry[ObjectType]):
    """Object and message types known to a robot's rules.

    A :class:`~mapfocus.registry.Registry` of the object types (names,
    ``get``, ``in``, ...: the entries live in :attr:`object_types`), filled
    from the ``mapfocus.types`` entry-point group; a plugin's hook declares
    with :meth:`add_object_type` and :meth:`add_message_type`. Unlike the
    other kinds, declaring a type again is no error: its attributes are
    merged, which is how a rule file adds attributes to a built-in type.
    (:meth:`~mapfocus.registry.Registry.add` still refuses a name twice.)

    >>> reg = TypeRegistry()
    >>> reg.add_object_type(ObjectType("crate", {"kg": AttributeSpec("kg", "float")}))
    >>> reg.add_object_type(ObjectType("crate", {"fragile": AttributeSpec("fragile", "bool")}))
    >>> reg.names(), sorted(reg.get("crate").attributes)
    (['crate'], ['fragile', 'kg'])
    """

    kind = "object type"
    plugin_kind = "types"

    object_types: dict[str, ObjectType] = field(default_factory=dict)
    message_types: dict[str, MessageType] = field(default_factory=dict)

    def _table(self) -> dict[str, ObjectType]:
        return self.object_types

    def copy(self) -> Self:
        """An independent registry with the same declarations (plugins loaded if due)."""
        self._ready()
        return dataclasses.replace(self, object_types=dict(self.object_types),
                                   message_types=dict(self.message_types))

    def add_object_type(self, otype: ObjectType) -> None:
        """Declare ``otype``; an existing type gains its attributes (merged)."""
        old = self.object_types.get(otype.name)
        if old is None:
            self.object_types[otype.name] = otype
            return
        merged = dict(old.attributes)
        merged.update(otype.attributes)
        placement = otype.placement if otype.placement != "any" else old.placement
        self.object_types[otype.name] = ObjectType(
            otype.name, merged, placement, otype.doc or old.doc
        )

    def add_message_type(self, mtype: MessageType) -> None:
        """Declare ``mtype``; its fields become attributes of ``communication``
        (when that type is declared), since a received message is a
        communication object whose attributes are its fields. A field that
        another declaration gives another kind is ``any`` there (its value is
        then checked where it is read, not when the message arrives).

        >>> reg = TypeRegistry({"communication": ObjectType("communication")})
        >>> reg.add_message_type(MessageType("a", {"n": AttributeSpec("n", "int")}))
        >>> reg.add_message_type(MessageType("b", {"n": AttributeSpec("n", "str")}))
        >>> reg.get("communication").attributes["n"].kind
        'any'
        """
        self.message_types[mtype.name] = mtype
        comm = self.object_types.get("communication")
        if comm is None or not mtype.fields:
            return
        attrs = dict(comm.attributes)
        for name, spec in mtype.fields.items():
            old = attrs.get(name)
            if old is None:
                attrs[name] = spec
            elif old.kind != spec.kind and old.kind != "any":
                attrs[name] = AttributeSpec(name, "any", old.doc)
        if attrs != comm.attributes:
            self.object_types["communication"] = dataclasses.replace(comm, attributes=attrs)

    def problems(self, obj: WorldObject) -> list[str]:
        """What is wrong with ``obj`` under these declarations (empty if fine)."""
        otype = self.object_types.get(obj.type)
        if otype is None:
            return [f"unknown object type '{obj.type}'"]
        out: list[str] = []
        is_ew = isinstance(obj.location, Everywhere)
        if otype.placement == "point" and is_ew:
            out.append(f"objects of type '{obj.type}' are located at a point, not EVERYWHERE")
        if otype.placement == "everywhere" and obj.location is not EVERYWHERE:
            out.append(f"objects of type '{obj.type}' are located EVERYWHERE")
        specs, always = otype.attributes, _ALWAYS
        for name, value in obj.attributes.items():
            spec = specs.get(name)
            if spec is None:
                out.append(f"type '{obj.type}' has no attribute '{name}'")
            elif value.__class__ in always.get(spec.kind, ()):
                # A float for a float, a string for an id, ...: what value_matches
                # would accept without looking (a check per upsert, thousands a second).
                continue
            elif not value_matches(spec.kind, value):
                out.append(
                    f"attribute '{name}' of type '{obj.type}' expects {spec.kind}, "
                    f"got {type(value).__name__}"
                )
        return out
