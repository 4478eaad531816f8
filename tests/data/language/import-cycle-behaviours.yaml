# These behaviours import the rules that import them.
version: 1
kind: behaviours
imports: [import-cycle-rules.yaml]
llb:
  Wander:
    action: wander
