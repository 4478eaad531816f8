# 'children' is written as a mapping instead of a list.
version: 1
kind: behaviours
llb:
  GoToItem:
    action: move_to_nearest
    with: {type: item}
  CatchItem:
    action: catch_item
hlb:
  GET-ITEM:
    tree:
      sequence:
        memory: true
        children:
          first: GoToItem
          then: CatchItem
