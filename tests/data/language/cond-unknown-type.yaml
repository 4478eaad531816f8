# A condition quantifies over 'puck', a type never declared.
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
          - condition: "any puck where distance < 0.2"
          - CatchItem
