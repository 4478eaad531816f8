# 'where' for 'at'.
version: 1
kind: rules
messages:
  item_report:
    fields: {item: id, position: point}
    becomes: {type: item, id: item, where: position}
