# A typo in a parameter kind: 'flaot'.
version: 1
kind: behaviours
llb:
  GoToItem:
    params:
      speed: {kind: flaot, default: 0.4}
    action: move_to_nearest
    with: {type: item, speed: $speed}
