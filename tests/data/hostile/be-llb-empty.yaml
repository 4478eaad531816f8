version: 1
kind: behaviours
llb:
  Wander: {}
