# The condition reads '$reach', but the HLB declares 'radius'.
version: 1
kind: behaviours
llb:
  CatchItem:
    action: catch_item
hlb:
  GRASP:
    params: {radius: {kind: float, default: 0.2}}
    tree:
      sequence:
        memory: false
        children:
          - condition: "any item where distance < $reach"
          - CatchItem
