# A typo in the file kind: 'behaviour'.
version: 1
kind: behaviour
llb:
  Wander:
    action: wander
