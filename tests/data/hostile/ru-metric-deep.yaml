version: 1
kind: rules
imports: [_min-behaviours.yaml]
focus:
  metrics:
    item: {all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [{all: [everywhere]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}]}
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
