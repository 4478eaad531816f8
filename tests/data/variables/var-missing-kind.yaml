# A declaration without a kind.
version: 1
kind: behaviours
variables:
  target: {default: none}
