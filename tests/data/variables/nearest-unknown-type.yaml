# nearest over a type nobody declared.
version: 1
kind: behaviours
variables:
  target: {kind: id, default: none}
llb:
  Pick:
    action: set
    with: {var: target, value: nearest puck}
