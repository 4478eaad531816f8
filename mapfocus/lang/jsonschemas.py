"""JSON Schemas of every mapfocus file kind, for editors and tools.

``mapfocus schema KIND`` prints one; with the yaml-language-server
convention, a first line such as
``# yaml-language-server: $schema=schemas/behaviours.json`` gives authors
completion and checking as they type. The schemas describe the shape;
``mapfocus validate`` checks everything else (references, types,
conditions, cycles) with positions.

Nothing here is written by hand: each schema is rendered from the
declarations the loaders check with (:mod:`mapfocus.lang.schema` objects).
The top-level keys of a kind are the loader's own
(:data:`mapfocus.lang.rules.TOP_KEYS`), each section's shape comes from the
module that parses it -- types (:data:`mapfocus.lang.rules.TYPE_SCHEMA`),
messages (:mod:`mapfocus.lang.messagespec`), behaviours
(:data:`mapfocus.lang.behaviourfiles.DEFINITIONS`), the Selector
(:data:`mapfocus.lang.selector.SELECTOR`), scenarios
(:data:`mapfocus.lang.scenario.SCENARIO_SCHEMA`) -- so a key added to a
declaration is accepted by ``mapfocus validate`` and offered by editors
alike. The committed ``schemas/KIND.json`` are this module's output
(``mapfocus schema KIND > schemas/KIND.json``; a test compares them).

>>> sorted(SCHEMAS)
['behaviours', 'rules', 'scenario']
>>> SCHEMAS["rules"]["properties"]["kind"]
{'const': 'rules'}
>>> sorted(SCHEMAS["behaviours"]["$defs"]["node"])
['anyOf', 'description']
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Final

from mapfocus.lang.behaviourfiles import DEFINITIONS, NODE
from mapfocus.lang.focusspec import FOCUS
from mapfocus.lang.kinds import FILE_KINDS, LAYERS, FileKind
from mapfocus.lang.messagespec import MESSAGE_SCHEMA
from mapfocus.lang.protocolspec import PROTOCOL
from mapfocus.lang.ruleparams import PARAMS
from mapfocus.lang.rules import SUPPORTED_VERSIONS, TOP_KEYS, TYPE_SCHEMA
from mapfocus.lang.scenario import SCENARIO_SCHEMA, SCENARIO_VERSIONS
from mapfocus.lang.schema import JSON_SCHEMA_DIALECT, JSONSchema, List, MapOf, Str
from mapfocus.lang.selector import SELECTOR
from mapfocus.lang.variables import VARIABLES

__all__ = ["SCHEMAS", "file_schema"]

_TITLES: Final[Mapping[FileKind, str]] = {
    "rules": "mapfocus rule file",
    "behaviours": "mapfocus behaviour file",
    "scenario": "mapfocus scenario file",
}


def _shared() -> dict[str, JSONSchema]:
    """Sections every rule and behaviour file may hold: defined once per
    document and referred to, as the loader reads them alike in both kinds."""
    return {
        "imports": {**List(Str()).to_json_schema(),
                    "description": "files to import, relative to this one"},
        "types": {**MapOf(TYPE_SCHEMA).to_json_schema(), "description": "object types"},
        "messages": {**MapOf(MESSAGE_SCHEMA).to_json_schema(),
                     "description": "message types"},
    }


def _sections() -> dict[str, JSONSchema]:
    """Each section's schema, rendered from the declaration its parser reads
    (afresh on every call: what the declarations say now)."""
    return {
        **{key: {"$ref": f"#/$defs/{key}"} for key in _shared()},
        "focus": FOCUS.to_json_schema(),
        "conditions": {**MapOf(Str()).to_json_schema(),
                       "description": "named conditions: name -> expression"},
        "selector": SELECTOR.to_json_schema(),
        "variables": {**VARIABLES.to_json_schema(),
                      "description": "per-robot variables: name -> {kind, default}"},
        "params": {**PARAMS.to_json_schema(),
                   "description": "rule parameters ($NAME in the conditions and the "
                                  "Selector): name -> {kind, default}; a scenario sets them"},
        **{layer: MapOf(DEFINITIONS[layer]).to_json_schema() for layer in LAYERS},
        "protocols": {**MapOf(PROTOCOL).to_json_schema(),
                      "description": "coordination protocols: name -> roles and states"},
    }


def _header(kind: FileKind, versions: Sequence[int]) -> JSONSchema:
    version: JSONSchema = ({"const": versions[0]} if len(versions) == 1
                           else {"enum": list(versions)})
    return {"version": {**version, "description": "format version"}, "kind": {"const": kind}}


def _rule_file(kind: FileKind) -> JSONSchema:
    """A rule or behaviour file: the loader's top-level keys, each section's schema."""
    properties = _header(kind, SUPPORTED_VERSIONS[kind])
    sections = _sections()
    for key in TOP_KEYS[kind]:
        if key in properties:
            continue
        if key not in sections:  # a section the loader reads and no schema renders
            raise KeyError(f"no JSON Schema for the '{key}' section of {kind} files")
        properties[key] = sections[key]
    defs = _shared()
    if any(key in LAYERS for key in TOP_KEYS[kind]):
        defs[NODE.name] = NODE.definition()
    return {"$schema": JSON_SCHEMA_DIALECT, "title": _TITLES[kind], "type": "object",
            "required": ["version", "kind"], "additionalProperties": False,
            "properties": properties, "$defs": defs}


def _scenario() -> JSONSchema:
    """The scenario loader's own schema, with the header as the other kinds have it."""
    body = SCENARIO_SCHEMA.to_json_schema()
    properties = {**body["properties"], **_header("scenario", SCENARIO_VERSIONS)}
    return {"$schema": JSON_SCHEMA_DIALECT, **body, "title": _TITLES["scenario"],
            "required": ["version", "kind", *body["required"]], "properties": properties}


def file_schema(kind: FileKind) -> JSONSchema:
    """The JSON Schema document of files of ``kind``, rendered now.

    >>> file_schema("behaviours")["properties"]["cb"]["additionalProperties"]["required"]
    ['roles', 'protocol']
    """
    return _scenario() if kind == "scenario" else _rule_file(kind)


#: Every file kind's schema, by kind.
SCHEMAS: Final[dict[str, JSONSchema]] = {kind: file_schema(kind) for kind in FILE_KINDS}
