# A variable name that var.NAME could never read.
version: 1
kind: behaviours
variables:
  my-target: {kind: id}
