# Items are located at a point: an item report needs 'at'.
version: 1
kind: rules
messages:
  item_report:
    fields: {item: id}
    becomes: {type: item, id: item}
