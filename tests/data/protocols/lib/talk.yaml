# Messages of a small protocol whose conversation field is 'talk' (shout lacks it).
version: 1
kind: rules
messages:
  shout:
    doc: anyone there?
    fields: {}
  reply:
    doc: me
    fields: {talk: id}
