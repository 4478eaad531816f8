# PATROL refers to itself: a tree cannot contain itself.
version: 1
kind: behaviours
llb:
  Wander:
    action: wander
hlb:
  PATROL:
    tree:
      sequence:
        memory: true
        children:
          - Wander
          - PATROL
