# 'speed' is a number in m/s, not a word.
version: 1
kind: behaviours
llb:
  Wander:
    action: wander
    with:
      speed: fast
      turn_every: 3.0
