# 'type' names an object type; 3 is a number.
version: 1
kind: behaviours
llb:
  GoToItem:
    action: move_to_nearest
    with: {type: 3, speed: 0.4}
