# The message kind every case sends (not a case itself: it is below lib/).
version: 1
kind: rules
messages:
  item_report:
    doc: I saw this item there
    fields: {item: id, position: point, seen: int}
    becomes: {type: item, id: item, at: position}
