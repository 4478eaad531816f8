version: 1
kind: behaviours
llb:
  Wander:
    doc: move at random
    action: wander
    with: {speed: .nan, turn_every: 6.0}
