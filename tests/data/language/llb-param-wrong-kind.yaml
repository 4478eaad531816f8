# '$target' is declared as an object type, but 'speed' expects a number.
version: 1
kind: behaviours
llb:
  GoTo:
    params:
      target: {kind: type, default: item}
    action: move_to_nearest
    with: {type: $target, speed: $target}
