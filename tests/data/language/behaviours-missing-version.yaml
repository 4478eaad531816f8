# No 'version' key.
kind: behaviours
llb:
  Wander:
    action: wander
