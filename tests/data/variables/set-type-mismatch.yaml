# An id stored in an int variable.
version: 1
kind: behaviours
variables:
  reported: {kind: int, default: 0}
llb:
  Choose:
    action: set
    with: {var: reported, value: nearest item where held_by == none}
