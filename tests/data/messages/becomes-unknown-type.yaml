# A report becomes an object of a type nobody declared ('itme').
version: 1
kind: rules
messages:
  item_report:
    fields: {item: id, position: point}
    becomes: {type: itme, id: item, at: position}
