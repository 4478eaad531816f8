# move_to with a mapping where an expression belongs.
version: 1
kind: behaviours
llb:
  Go:
    action: move_to
    with: {target: {x: 1, y: 2}}
