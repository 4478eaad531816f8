# A typo in the object type the robot moves to: 'itme'.
version: 1
kind: behaviours
llb:
  GoToItem:
    action: move_to_nearest
    with: {type: itme, speed: 0.4}
