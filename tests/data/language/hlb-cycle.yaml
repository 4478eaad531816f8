# SEARCH uses EXPLORE, which uses SEARCH again: composition must not loop.
version: 1
kind: behaviours
llb:
  Wander:
    action: wander
hlb:
  SEARCH:
    tree:
      selector:
        memory: false
        children:
          - condition: "any item where distance < 1.0"
          - EXPLORE
  EXPLORE:
    tree:
      sequence:
        memory: true
        children:
          - Wander
          - SEARCH
