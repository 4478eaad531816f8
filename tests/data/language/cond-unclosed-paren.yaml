# An unclosed parenthesis in a condition.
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
          - condition: "me.holding == none and (any item where distance < 0.2"
          - CatchItem
