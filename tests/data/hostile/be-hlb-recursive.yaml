version: 1
kind: behaviours
hlb:
  A: {tree: {sequence: [B]}}
  B: {tree: {sequence: [A]}}
llb:
  Wander:
    doc: move at random
    action: wander
    with: {speed: 0.3, turn_every: 6.0}
