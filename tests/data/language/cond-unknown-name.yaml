# 'distance' outside a 'where' clause names nothing.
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
          - condition: "distance < 0.2"
          - CatchItem
