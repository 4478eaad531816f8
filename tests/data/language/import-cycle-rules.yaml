# The rules import behaviours that import these rules back.
version: 1
kind: rules
imports: [import-cycle-behaviours.yaml]
conditions:
  holding: "me.holding != none"
selector:
  initial: searching
  states:
    searching:
      rules:
        - {run: Wander}
      final: true
