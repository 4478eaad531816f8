# A typo in an LLB key: 'wiht' for 'with'.
version: 1
kind: behaviours
llb:
  GoToItem:
    action: move_to_nearest
    wiht: {type: item, speed: 0.4}
