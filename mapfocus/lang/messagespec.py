"""The ``messages:`` section of rule files: message kinds, their fields, what they mean.

::

    messages:
      help_call:
        doc: I hold an item and need a mate to carry it home
        fields: {call: id, concerns: id, position: point}
        intention: {kind: carry, concerns: concerns}
      release:
        support: ends                          # its part in the carry rule
        fields: {call: id}
        intention: end

Every received message becomes a ``communication`` object whose attributes
are its fields (:func:`mapfocus.model.messages.as_world_object`); protocols
(:mod:`mapfocus.lang.protocolspec`) send and receive them. Two keys say what
the message means beyond its fields, to the simulator and to the receiver:

* ``support`` -- its part in the simulator's carry rule
  (:mod:`mapfocus.sim.support`): ``opens`` (the holder names a supporter),
  ``declares`` (the supporter declares its support) or ``ends``; the
  scenario's ``task:`` may name other kinds instead;
* ``intention`` -- what the message tells the receiver's world model of its
  sender: ``{kind: K, concerns: F}`` makes the sender's ``intention`` object
  say it intends ``K`` about the value of field ``F`` (or about the robot
  the message is sent to, ``addressee``, the default); ``end`` deletes it.

Any message may also say what else the receiver's World Modeler makes of it:

* ``becomes`` -- ``{type: T, id: F, at: P}``: an object of type ``T`` whose
  id is the value of field ``F`` (an ``id`` or ``str`` field), located at the
  value of field ``P`` (a ``point`` field; leave ``at`` out for an object
  located EveryWhere), is inserted or updated, with the message as its source
  (:class:`~mapfocus.model.messages.Becomes`). ``T`` is a type declared
  before (built in, in this file's ``types:`` or in a file it imports).

  ::

      item_report:
        fields: {item: id, position: point}
        becomes: {type: item, id: item, at: position}

>>> from mapfocus.diagnostics import Diagnostics
>>> from mapfocus.lang.schema import validate
>>> from mapfocus.lang.yamlsource import load_yaml_text
>>> sink = Diagnostics()
>>> node = load_yaml_text("fields: {call: id}\\nintention: {kind: lead, concerns: cal}\\n")
>>> validate(node, MESSAGE_SCHEMA, sink, "messages.confirm")["intention"]
INVALID
>>> print(sink.items[0].format())  # doctest: +NORMALIZE_WHITESPACE
<string>:2:35: error[unknown-field]: the intention concerns 'cal', which is neither a field
    of the message nor 'addressee' (at messages.confirm.intention.concerns);
    did you mean 'call'?
"""

from __future__ import annotations

from typing import Any, Final

from mapfocus.diagnostics import Diagnostics, did_you_mean
from mapfocus.lang.schema import INVALID, Custom, Field, Invalid, Map, MapOf, OneOf, Str
from mapfocus.lang.yamlsource import MapNode, Node
from mapfocus.model.messages import END_OF_INTENTION, SUPPORT_STEPS, Becomes, Intention
from mapfocus.model.objecttypes import ATTR_KINDS, AttributeSpec, MessageType

__all__ = ["ATTRIBUTE", "BECOMES", "END", "INTENTION", "MESSAGE_SCHEMA", "attribute_spec",
           "message_type"]

#: An attribute of an object type, or a field of a message: a kind, or
#: ``{kind, doc}``.
ATTRIBUTE: Final = OneOf(
    Str(enum=list(ATTR_KINDS)),
    Map({"kind": Field(Str(enum=list(ATTR_KINDS)), required=True),
         "doc": Field(Str(), default="")}, name="attribute"),
)
#: The word that declares a message ending its sender's intention.
END: Final = "end"
INTENTION: Final = OneOf(
    Str(enum=[END]),
    Map({
        "kind": Field(Str(), required=True, doc="what the sender intends (carry, support, ...)"),
        "concerns": Field(Str(), default="addressee",
                          doc="the field naming what it is about, or addressee"),
    }, name="intention"),
    doc="what the message tells the receiver of its sender's intention; end: it has none",
)
BECOMES: Final = Map({
    "type": Field(Str(), required=True, doc="the object type the message becomes"),
    "id": Field(Str(), required=True, doc="the field whose value is the object's id"),
    "at": Field(Str(), doc="the point field where the object is (none: EveryWhere)"),
}, name="becomes", doc="what else the receiver's World Modeler makes of the message")
_MESSAGE = Map({
    "doc": Field(Str(), default=""),
    "support": Field(Str(enum=list(SUPPORT_STEPS)),
                     doc="its part in the simulator's carry rule: opens, declares or ends"),
    "fields": Field(MapOf(ATTRIBUTE), default={}),
    "intention": Field(INTENTION),
    "becomes": Field(BECOMES),
}, name="message type")
#: The field kinds each key of ``becomes`` accepts.
_BECOMES_KINDS: Final = {"id": ("id", "str", "any"), "at": ("point", "any")}


def _check_message(node: Node, sink: Diagnostics, key_path: str) -> dict[str, Any] | Invalid:
    """The entry's shape, then: an intention concerns a field the message has."""
    value = _MESSAGE.check(node, sink, key_path)
    if value is INVALID:
        return INVALID
    intention, fields = value.get("intention"), value.get("fields")
    if not isinstance(fields, dict):
        return value
    if isinstance(value.get("becomes"), dict):
        assert isinstance(node, MapNode)  # _MESSAGE accepted it
        value["becomes"] = _check_becomes(value["becomes"], fields, node, sink, key_path)
    if not isinstance(intention, dict):
        return value
    concerns = intention.get("concerns")
    if concerns == "addressee" or concerns in fields or not isinstance(concerns, str):
        return value
    assert isinstance(node, MapNode)  # _MESSAGE accepted it
    at = node.get("intention")
    where = at.get("concerns") if isinstance(at, MapNode) else None
    sink.error((where or node).mark, "unknown-field",
               f"the intention concerns '{concerns}', which is neither a field of the message "
               "nor 'addressee'", hint=did_you_mean(concerns, [*fields, "addressee"]),
               key_path=f"{key_path}.intention.concerns")
    value["intention"] = INVALID
    return value


def _kind_of(value: Any) -> str | None:
    if isinstance(value, str):
        return value
    return value.get("kind") if isinstance(value, dict) else None


def _check_becomes(becomes: dict[str, Any], fields: dict[str, Any], node: MapNode,
                   sink: Diagnostics, key_path: str) -> dict[str, Any]:
    """``id`` and ``at`` name fields of the message, of the kinds they need; a
    key that does not is INVALID (and its siblings are still checked)."""
    at_node = node.get("becomes")
    for key, kinds in _BECOMES_KINDS.items():
        name = becomes.get(key)
        if not isinstance(name, str):
            continue
        where = at_node.get(key) if isinstance(at_node, MapNode) else None
        mark, path = (where or node).mark, f"{key_path}.becomes.{key}"
        if name not in fields:
            sink.error(mark, "unknown-field", f"'becomes' takes its {key} from '{name}', which "
                       "is not a field of the message", hint=did_you_mean(name, fields),
                       key_path=path)
            becomes[key] = INVALID
        elif _kind_of(fields[name]) not in kinds:
            sink.error(mark, "becomes-kind", f"field '{name}' is {_kind_of(fields[name])}; the "
                       f"{key} of the object it becomes must be {' or '.join(kinds[:-1])}",
                       key_path=path)
            becomes[key] = INVALID
    return becomes


#: The shape of a ``messages:`` entry (also exported as JSON Schema by
#: :mod:`mapfocus.lang.jsonschemas`).
MESSAGE_SCHEMA: Final = Custom(_check_message, name="message type",
                               json=_MESSAGE.to_json_schema())


def attribute_spec(name: str, value: Any) -> AttributeSpec:
    """The :class:`AttributeSpec` of a validated :data:`ATTRIBUTE`."""
    if isinstance(value, str):
        return AttributeSpec(name, value)  # type: ignore[arg-type]
    return AttributeSpec(name, value["kind"], value.get("doc", ""))


def message_type(name: str, decl: dict[str, Any]) -> MessageType:
    """The :class:`MessageType` a validated entry declares; parts that did not
    validate (INVALID) are left out, so the kind is still known.

    >>> message_type("bye", {"fields": {"call": "id"}, "intention": "end"}).intention
    Intention(kind=None, concerns='addressee')
    """
    declared = decl.get("fields")
    fields = {a: attribute_spec(a, v) for a, v in declared.items()
              if v is not INVALID} if isinstance(declared, dict) else {}
    step = decl.get("support")
    doc = decl.get("doc")
    becomes = decl.get("becomes")
    return MessageType(name, fields, doc if isinstance(doc, str) else "",
                       step if isinstance(step, str) else None,  # type: ignore[arg-type]
                       _intention(decl.get("intention")),
                       _becomes(becomes))


def _becomes(value: Any) -> Becomes | None:
    """The :class:`Becomes` of a ``becomes:`` that validated whole, else None."""
    if not isinstance(value, dict) or INVALID in value.values():
        return None
    kind, oid, at = value.get("type"), value.get("id"), value.get("at")
    if not isinstance(kind, str) or not isinstance(oid, str):
        return None  # a required key is missing: reported by the schema
    return Becomes(kind, oid, at if isinstance(at, str) else None)


def _intention(value: Any) -> Intention | None:
    if value == END:
        return END_OF_INTENTION
    if isinstance(value, dict) and isinstance(value.get("kind"), str):
        return Intention(value["kind"], str(value.get("concerns", "addressee")))
    return None
