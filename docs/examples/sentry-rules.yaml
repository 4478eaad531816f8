# yaml-language-server: $schema=../../schemas/rules.json
version: 1
kind: rules
imports: [sentry-behaviours.yaml]
focus:
  metrics:
    robot: {radius: {distance: 4.0, dims: 2}}
conditions:
  intruder: "any robot where distance < 3.0"
selector:
  initial: patrolling
  states:
    patrolling:
      rules:
        - {run: GUARD}
      final: true
