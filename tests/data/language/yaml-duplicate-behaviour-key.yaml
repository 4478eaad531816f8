# The same LLB name twice in one mapping: YAML would silently keep the last.
version: 1
kind: behaviours
llb:
  GoToItem:
    action: move_to_nearest
    with: {type: item, speed: 0.4}
  CatchItem:
    action: catch_item
  GoToItem:
    action: move_to_nearest
    with: {type: item, speed: 0.2}
