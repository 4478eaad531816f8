# A typo in a type name on the second line of a block-scalar condition ('itme').
version: 1
kind: behaviours
llb:
  CatchItem:
    action: catch_item
hlb:
  GRASP:
    tree:
      sequence:
        memory: false
        children:
          - condition: |
              me.holding == none and
              any itme where distance < 0.2
          - CatchItem
