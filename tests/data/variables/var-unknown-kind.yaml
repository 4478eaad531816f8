# A variable kind that does not exist.
version: 1
kind: behaviours
variables:
  target: {kind: idd, default: none}
