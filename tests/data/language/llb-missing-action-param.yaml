# move_to_nearest needs 'type': which objects to go to.
version: 1
kind: behaviours
llb:
  GoToItem:
    action: move_to_nearest
    with: {speed: 0.4, tolerance: 0.2}
