# Communication objects are located EveryWhere: they take no 'at'.
version: 1
kind: rules
messages:
  relay:
    fields: {item: id, position: point}
    becomes: {type: communication, id: item, at: position}
