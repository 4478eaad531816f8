# A parameter the action does not take: 'sped' for 'speed'.
version: 1
kind: behaviours
llb:
  GoToItem:
    action: move_to_nearest
    with:
      type: item
      sped: 0.4
