version: 1
kind: behaviours
llb:
  Wander:
    doc: move at random
    action: teleport
    with: {speed: 0.3, turn_every: 6.0}
