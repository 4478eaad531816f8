version: 1
kind: rules
imports: [_min-behaviours.yaml]
focus:
  metrics:
    item: {radius: {distance: far, dims: 2}}
conditions:
  idle: "me.holding == none"
selector:
  initial: searching
  states:
    searching:
      rules:
        - {when: idle, run: Wander}
        - {run: Wander}
      final: true
