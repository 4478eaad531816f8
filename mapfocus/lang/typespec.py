"""The ``types:`` and ``messages:`` sections, and the six built-in object types.

Every rule and behaviour file may declare object types (new ones, or
attributes added to existing ones) and message types. This module holds
their grammar and declares what validates into a
:class:`~mapfocus.model.objecttypes.TypeRegistry`; it is also what reads the
paper's six object types from package data (``mapfocus/data/builtin_types.yaml``),
which every plugin bundle starts from. It needs nothing of the rest of the
rule language, so the bundle (:mod:`mapfocus.lang.plugins`) and the rule
loader (:mod:`mapfocus.lang.rules`) can both build on it.

>>> sorted(builtin_types().object_types)
['communication', 'home', 'intention', 'item', 'obstacle', 'robot']
>>> builtin_types().object_types["item"].attributes["held_by"].kind
'id'
"""

from __future__ import annotations

from functools import cache
from importlib.resources import files
from typing import Any

from mapfocus.diagnostics import Diagnostics, did_you_mean
from mapfocus.errors import ConfigError
from mapfocus.lang.messagespec import ATTRIBUTE, MESSAGE_SCHEMA, attribute_spec, message_type
from mapfocus.lang.schema import INVALID, Field, Map, MapOf, Str, validate
from mapfocus.lang.yamlsource import MapNode, load_yaml
from mapfocus.model.objecttypes import PLACEMENTS, ObjectType, TypeRegistry

__all__ = ["TYPE_SCHEMA", "builtin_types", "declare_sections"]

_TYPE = Map(
    {
        "placement": Field(Str(enum=list(PLACEMENTS)), default="any",
                           doc="where objects of the type are located"),
        "doc": Field(Str(), default=""),
        "attributes": Field(MapOf(ATTRIBUTE), default={}),
    },
    name="object type",
)
#: The shape of a ``types:`` entry (also exported as JSON Schema by
#: :mod:`mapfocus.lang.jsonschemas`); a ``messages:`` entry's is
#: :data:`mapfocus.lang.messagespec.MESSAGE_SCHEMA`.
TYPE_SCHEMA = _TYPE


def declare_sections(root: MapNode, types: TypeRegistry, sink: Diagnostics) -> None:
    """Declare into ``types`` what the ``types:`` and ``messages:`` sections of
    ``root`` hold, reporting every problem to ``sink``."""
    for key, schema in (("types", MapOf(_TYPE)), ("messages", MapOf(MESSAGE_SCHEMA))):
        node = root.get(key)
        if node is None:
            continue
        value = validate(node, schema, sink, key)
        if value is INVALID:
            continue
        for name, decl in value.items():
            if decl is INVALID:
                continue
            # Declare what did validate, so one bad attribute does not make
            # every later use of the type an "unknown type" as well.
            attr_key = "attributes" if key == "types" else "fields"
            attrs = decl.get(attr_key)
            decl[attr_key] = {} if not isinstance(attrs, dict) else {
                a: v for a, v in attrs.items() if v is not INVALID}
            for k, default in (("placement", "any"), ("doc", "")):
                if decl.get(k, INVALID) is INVALID:
                    decl[k] = default
            if key == "messages" and isinstance(decl.get("becomes"), dict):
                decl["becomes"] = _becomes_type(decl["becomes"], types, node, name, sink)
            _declare(types, key, name, decl)


def _becomes_type(becomes: dict[str, Any], types: TypeRegistry, section: MapNode | Any,
                  name: str, sink: Diagnostics) -> dict[str, Any] | None:
    """The ``becomes`` of message ``name`` if its type is declared and can be
    where ``at`` puts it (None after reporting why not)."""
    if not isinstance(becomes.get("type"), str):
        return None  # reported by the schema
    otype = types.object_types.get(becomes["type"])
    entry = section.get(name) if isinstance(section, MapNode) else None
    decl = entry.get("becomes") if isinstance(entry, MapNode) else None
    at = decl.get("type") if isinstance(decl, MapNode) else None
    mark = (at or decl or entry or section).mark
    path = f"messages.{name}.becomes.type"
    if otype is None:
        sink.error(mark, "unknown-type", f"unknown object type '{becomes['type']}'",
                   hint=did_you_mean(becomes["type"], types.object_types), key_path=path)
        return None
    placement = "point" if becomes.get("at") else "everywhere"
    if otype.placement not in ("any", placement):
        sink.error(mark, "becomes-placement", f"objects of type '{otype.name}' are located "
                   f"{'at a point' if otype.placement == 'point' else 'EVERYWHERE'}: "
                   + ("give 'at', a point field" if placement == "everywhere"
                      else "leave 'at' out"), key_path=path)
        return None
    return becomes


def _declare(types: TypeRegistry, section: str, name: str, decl: dict[str, Any]) -> None:
    if section == "types":
        attrs = {a: attribute_spec(a, v) for a, v in decl["attributes"].items()}
        types.add_object_type(ObjectType(name, attrs, decl["placement"], decl["doc"]))
    else:
        types.add_message_type(message_type(name, decl))


_BUILTIN_KEY = "<builtin_types.yaml>"


@cache
def builtin_types() -> TypeRegistry:
    """The registry of the six built-in object types, read from package data
    (the same object every call: copy it before declaring into it)."""
    text = files("mapfocus").joinpath("data/builtin_types.yaml").read_text("utf-8")
    sink = Diagnostics()
    root = load_yaml(_BUILTIN_KEY, text=text, diagnostics=sink)
    types = TypeRegistry()
    if isinstance(root, MapNode):
        declare_sections(root, types, sink)
    if root is None or not isinstance(root, MapNode) or sink.has_errors:
        raise ConfigError(sink.sorted())  # a broken installation, not a user error
    return types
