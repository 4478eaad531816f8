"""The ``messages:`` section of rule files: message kinds, their fields, what they mean.

::

    messages:
      help_call:
        doc: I hold an item and need a mate to carry it home
        handshake: call                        # its step in the CB handshake
        fields: {call: id, concerns: id, position: point}
        intention: {kind: carry, concerns: concerns}
      release:
        handshake: release
        fields: {call: id}
        intention: end

Every received message becomes a ``communication`` object whose attributes
are its fields (:func:`mapfocus.model.messages.as_world_object`). Two keys
serve the recruitment handshake of :mod:`mapfocus.robot.protocol`, which
reads its message kinds from this very declaration (``rules/messages.yaml``)
instead of spelling them in code:

* ``handshake`` -- which step of the handshake the message is (one of
  :data:`~mapfocus.model.messages.HANDSHAKE_STEPS`);
* ``intention`` -- what the message tells the receiver's world model of its
  sender: ``{kind: K, concerns: F}`` makes the sender's ``intention`` object
  say it intends ``K`` about the value of field ``F`` (or about the robot
  the message is sent to, ``addressee``, the default); ``end`` deletes it.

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
from mapfocus.model.messages import END_OF_INTENTION, HANDSHAKE_STEPS, Intention
from mapfocus.model.objecttypes import ATTR_KINDS, AttributeSpec, MessageType

__all__ = ["ATTRIBUTE", "END", "INTENTION", "MESSAGE_SCHEMA", "attribute_spec", "message_type"]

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
_MESSAGE = Map({
    "doc": Field(Str(), default=""),
    "handshake": Field(Str(enum=list(HANDSHAKE_STEPS)),
                       doc="its step in the recruitment handshake (mapfocus.robot.protocol)"),
    "fields": Field(MapOf(ATTRIBUTE), default={}),
    "intention": Field(INTENTION),
}, name="message type")


def _check_message(node: Node, sink: Diagnostics, key_path: str) -> dict[str, Any] | Invalid:
    """The entry's shape, then: an intention concerns a field the message has."""
    value = _MESSAGE.check(node, sink, key_path)
    if value is INVALID:
        return INVALID
    intention, fields = value.get("intention"), value.get("fields")
    if not isinstance(intention, dict) or not isinstance(fields, dict):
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
    step = decl.get("handshake")
    doc = decl.get("doc")
    return MessageType(name, fields, doc if isinstance(doc, str) else "",
                       step if isinstance(step, str) else None,  # type: ignore[arg-type]
                       _intention(decl.get("intention")))


def _intention(value: Any) -> Intention | None:
    if value == END:
        return END_OF_INTENTION
    if isinstance(value, dict) and isinstance(value.get("kind"), str):
        return Intention(value["kind"], str(value.get("concerns", "addressee")))
    return None
