# A default of the wrong kind.
version: 1
kind: behaviours
variables:
  reported: {kind: int, default: many}
