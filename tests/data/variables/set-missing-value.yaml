# set without a value.
version: 1
kind: behaviours
variables:
  target: {kind: id, default: none}
llb:
  Clear:
    action: set
    with: {var: target}
