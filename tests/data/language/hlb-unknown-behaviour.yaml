# The tree refers to 'GoToItm', a typo for the LLB 'GoToItem'.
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
          - GoToItm
          - CatchItem
