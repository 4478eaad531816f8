# 'Wander' is already defined by the imported foraging behaviours.
version: 1
kind: behaviours
imports: [../../../behaviours/foraging.yaml]
llb:
  Wander:
    doc: a faster wander
    action: wander
    with: {speed: 0.6}
