# A point default with one coordinate.
version: 1
kind: behaviours
variables:
  goal: {kind: point, default: [1.0]}
