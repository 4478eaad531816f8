version: 1
kind: rules
imports: [_min-behaviours.yaml]
focus:
  metrics:
    item: {radius: {distance: 2.0, dims: 4}}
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
