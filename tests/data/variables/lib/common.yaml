version: 1
kind: behaviours
variables:
  target: {kind: id, default: none}
