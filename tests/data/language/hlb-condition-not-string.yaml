# A condition written as a YAML mapping instead of an expression string.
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
          - condition: {any: item, where: distance < 0.2}
          - CatchItem
