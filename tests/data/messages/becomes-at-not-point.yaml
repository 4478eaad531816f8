# The object's place comes from a field that is no point.
version: 1
kind: rules
messages:
  item_report:
    fields: {item: id, x: float}
    becomes: {type: item, id: item, at: x}
