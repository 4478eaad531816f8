# A named condition of a rule file reads an undeclared variable.
version: 1
kind: rules
variables:
  target: {kind: id, default: none}
conditions:
  chosen: "var.tagret != none"
