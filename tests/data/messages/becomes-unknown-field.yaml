# 'at' names a field the message does not have.
version: 1
kind: rules
messages:
  item_report:
    fields: {item: id, position: point}
    becomes: {type: item, id: item, at: positon}
