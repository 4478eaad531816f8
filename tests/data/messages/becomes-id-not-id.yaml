# The object's id comes from a number field.
version: 1
kind: rules
messages:
  item_report:
    fields: {item: int, position: point}
    becomes: {type: item, id: item, at: position}
