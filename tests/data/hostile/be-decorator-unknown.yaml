version: 1
kind: behaviours
hlb:
  A: {tree: {forever_and_ever: Wander}}
llb:
  Wander:
    doc: move at random
    action: wander
    with: {speed: 0.3, turn_every: 6.0}
