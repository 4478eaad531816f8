"""JSON Schemas of every mapfocus file kind, for editors and tools.

``mapfocus schema KIND`` prints one; with the yaml-language-server
convention, a first line such as
``# yaml-language-server: $schema=schemas/behaviours.json`` gives authors
completion and checking as they type. The schemas describe the shape;
``mapfocus validate`` checks everything else (references, types,
conditions, cycles) with positions.

>>> sorted(SCHEMAS)
['behaviours', 'rules', 'scenario']
>>> SCHEMAS["rules"]["properties"]["kind"]
{'const': 'rules'}
"""

from __future__ import annotations

from typing import Any

from mapfocus.lang.focusspec import FOCUS_JSON_SCHEMA
from mapfocus.lang.rules import MESSAGE_SCHEMA, TYPE_SCHEMA
from mapfocus.lang.scenario import SCENARIO_SCHEMA
from mapfocus.lang.schema import MapOf
from mapfocus.lang.treespec import DECORATOR_PARAMS, DECORATORS

_DIALECT = "https://json-schema.org/draft/2020-12/schema"
# Types and messages are checked by the rule loader's own schemas: export those.
_COMMON_DEFS: dict[str, Any] = {
    "types": {**MapOf(TYPE_SCHEMA).to_json_schema(), "description": "object types"},
    "messages": {**MapOf(MESSAGE_SCHEMA).to_json_schema(), "description": "message types"},
    "imports": {"type": "array", "items": {"type": "string"},
                "description": "files to import, relative to this one"},
}


def _header(kind: str) -> dict[str, Any]:
    return {
        "version": {"const": 1, "description": "format version"},
        "kind": {"const": kind},
        "imports": {"$ref": "#/$defs/imports"},
        "types": {"$ref": "#/$defs/types"},
        "messages": {"$ref": "#/$defs/messages"},
    }


def _decorator_schemas() -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for kind in DECORATORS:
        pname = DECORATOR_PARAMS.get(kind)
        if pname is None:
            body: dict[str, Any] = {"$ref": "#/$defs/node"}
        else:
            body = {"type": "object", "required": [pname, "child"],
                    "additionalProperties": False,
                    "properties": {pname: {"type": "number", "exclusiveMinimum": 0},
                                   "child": {"$ref": "#/$defs/node"}}}
        out.append({"type": "object", "required": [kind], "additionalProperties": False,
                    "properties": {kind: body}})
    return out


def _composite(kind: str) -> dict[str, Any]:
    props: dict[str, Any] = {"children": {"type": "array", "minItems": 1,
                                          "items": {"$ref": "#/$defs/node"}},
                             "name": {"type": "string"}}
    required = ["children"]
    if kind == "parallel":
        props["policy"] = {"enum": ["success_on_all", "success_on_one"]}
        props["synchronise"] = {"type": "boolean"}
    else:
        props["memory"] = {"type": "boolean"}
        required.append("memory")
    return {"type": "object", "required": [kind], "additionalProperties": False,
            "properties": {kind: {"type": "object", "required": required,
                                  "additionalProperties": False, "properties": props}}}


_KEYWORDS = ["sequence", "selector", "fallback", "parallel", "condition", "action",
             *DECORATORS]
_NODE: dict[str, Any] = {
    "description": "a behaviour name, a reference with arguments, a condition, an action, "
                   "a composite or a decorator",
    "anyOf": [
        {"type": "string"},
        {"type": "object", "required": ["condition"], "additionalProperties": False,
         "properties": {"condition": {"type": "string"}}},
        {"type": "object", "required": ["action"], "additionalProperties": False,
         "properties": {"action": {"type": "string"}, "with": {"type": "object"},
                        "name": {"type": "string"}}},
        *(_composite(k) for k in ("sequence", "selector", "fallback", "parallel")),
        *_decorator_schemas(),
        {"type": "object", "minProperties": 1, "maxProperties": 1,
         "propertyNames": {"not": {"enum": _KEYWORDS}},
         "additionalProperties": {"type": ["object", "null"]},
         "description": "a behaviour called with arguments"},
    ],
}
_PARAMS = {"type": "object", "additionalProperties": {"oneOf": [
    {"enum": ["float", "int", "bool", "str", "type", "message"]},
    {"type": "object", "required": ["kind"], "additionalProperties": False,
     "properties": {"kind": {"enum": ["float", "int", "bool", "str", "type", "message"]},
                    "default": {}, "doc": {"type": "string"}}},
]}}
_LLB = {"type": "object", "required": ["action"], "additionalProperties": False,
        "properties": {"doc": {"type": "string"}, "params": _PARAMS,
                       "action": {"type": "string", "description": "a registered action"},
                       "with": {"type": "object"}}}
_HLB = {"type": "object", "required": ["tree"], "additionalProperties": False,
        "properties": {"doc": {"type": "string"}, "params": _PARAMS,
                       "tree": {"$ref": "#/$defs/node"}}}
_CB = {
    "type": "object", "required": ["roles", "recruit", "abort"],
    "additionalProperties": False,
    "properties": {
        "doc": {"type": "string"}, "params": _PARAMS,
        "roles": {"type": "object", "minProperties": 2, "additionalProperties": {
            "type": "object", "required": ["runs"], "additionalProperties": False,
            "properties": {"runs": {"$ref": "#/$defs/node"}, "doc": {"type": "string"},
                           "complete": {"type": "string"}}}},
        "recruit": {"type": "object", "required": ["by"], "additionalProperties": False,
                    "properties": {
                        "by": {"type": "string"},
                        **{k: {"type": "string"} for k in ("call", "accept", "refuse",
                                                           "confirm", "dismiss")},
                        **{k: {"type": "number", "exclusiveMinimum": 0}
                           for k in ("call_timeout", "confirm_timeout", "answer_window")}}},
        "abort": {"type": "object", "required": ["mate_lost"], "additionalProperties": False,
                  "properties": {"mate_lost": {"type": "number", "exclusiveMinimum": 0},
                                 "timeout": {"type": "number", "exclusiveMinimum": 0}}},
        "complete": {"type": "string", "description": "condition"},
    },
}
_RULE = {"type": "object", "required": ["run"], "additionalProperties": False,
         "properties": {"when": {"type": "string"}, "run": {"type": "string"},
                        "role": {"type": "string"}, "choose": {"type": "object"}}}
_SELECTOR = {
    "type": "object", "required": ["initial", "states"], "additionalProperties": False,
    "properties": {
        "initial": {"type": "string"},
        "states": {"type": "object", "minProperties": 1, "additionalProperties": {
            "type": "object", "required": ["rules"], "additionalProperties": False,
            "properties": {
                "doc": {"type": "string"}, "final": {"type": "boolean"},
                "rules": {"type": "array", "minItems": 1, "items": _RULE},
                "transitions": {"type": "array", "items": {
                    "type": "object", "required": ["when", "to"], "additionalProperties": False,
                    "properties": {"when": {"type": "string"}, "to": {"type": "string"}}}},
            }}},
    },
}

def _scenario() -> dict[str, Any]:
    """The scenario loader's own schema, with the header as the other kinds have it."""
    body = SCENARIO_SCHEMA.to_json_schema()
    props = {**body["properties"], "version": {"const": 1, "description": "format version"},
             "kind": {"const": "scenario"}}
    return {"$schema": _DIALECT, **body, "title": "mapfocus scenario file",
            "required": ["version", "kind", *body["required"]], "properties": props}


SCHEMAS: dict[str, dict[str, Any]] = {
    "rules": {
        "$schema": _DIALECT, "title": "mapfocus rule file", "type": "object",
        "required": ["version", "kind"], "additionalProperties": False,
        "properties": {**_header("rules"), "focus": FOCUS_JSON_SCHEMA,
                       "conditions": {"type": "object",
                                      "additionalProperties": {"type": "string"}},
                       "selector": _SELECTOR},
        "$defs": _COMMON_DEFS,
    },
    "behaviours": {
        "$schema": _DIALECT, "title": "mapfocus behaviour file", "type": "object",
        "required": ["version", "kind"], "additionalProperties": False,
        "properties": {**_header("behaviours"),
                       "llb": {"type": "object", "additionalProperties": _LLB},
                       "hlb": {"type": "object", "additionalProperties": _HLB},
                       "cb": {"type": "object", "additionalProperties": _CB}},
        "$defs": {**_COMMON_DEFS, "node": _NODE},
    },
    "scenario": _scenario(),
}
