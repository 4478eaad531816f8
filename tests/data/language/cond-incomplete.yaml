# A comparison with nothing after '=='.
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
          - condition: "me.holding =="
          - CatchItem
