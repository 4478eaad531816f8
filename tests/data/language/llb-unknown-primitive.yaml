# A typo in the action primitive of an LLB: 'move_to_neares'.
version: 1
kind: behaviours
llb:
  GoToItem:
    doc: move toward the nearest item
    action: move_to_neares
    with: {type: item, speed: 0.4}
