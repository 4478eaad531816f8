# Message types and extra attributes on a built-in type (valid).
version: 1
kind: rules
types:
  item:
    attributes:
      colour: {kind: str, doc: paint colour}
messages:
  help_call:
    doc: a robot asks for help with an item
    fields:
      item: id
      where: point
  help_answer:
    fields: {item: id, eta: float}
focus:
  default: everywhere
  metrics:
    item: {radius: 1.5}
