# 'becomes' needs the field that gives the object's id.
version: 1
kind: rules
messages:
  item_report:
    fields: {item: id, position: point}
    becomes: {type: item, at: position}
