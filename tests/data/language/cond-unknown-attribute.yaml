# 'colour' is not an attribute of items (nor a built-in field).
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
          - condition: "any item where colour == 'red' and distance < 0.2"
          - CatchItem
