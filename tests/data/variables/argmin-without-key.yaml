# argmin needs a key to rank by.
version: 1
kind: behaviours
variables:
  mate: {kind: id, default: none}
llb:
  Pick:
    action: set
    with: {var: mate, value: "argmin(robot where holding == none)"}
