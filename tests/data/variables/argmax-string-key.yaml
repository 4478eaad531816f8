# argmax ranks by a number, not an id.
version: 1
kind: behaviours
variables:
  mate: {kind: id, default: none}
llb:
  Pick:
    action: set
    with: {var: mate, value: "argmax(robot, id)"}
