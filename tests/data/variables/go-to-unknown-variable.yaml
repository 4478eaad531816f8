# go_to reads a variable that is not declared.
version: 1
kind: behaviours
variables:
  mate: {kind: id, default: none}
llb:
  Join:
    action: go_to
    with: {robot: var.mates}
