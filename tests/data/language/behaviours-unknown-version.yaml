# Format version 2 of behaviour files does not exist (yet).
version: 2
kind: behaviours
llb:
  Wander:
    action: wander
