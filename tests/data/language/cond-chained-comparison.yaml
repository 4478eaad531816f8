# Comparisons do not chain: '0.1 < distance < 0.3'.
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
          - condition: "any item where 0.1 < distance < 0.3"
          - CatchItem
