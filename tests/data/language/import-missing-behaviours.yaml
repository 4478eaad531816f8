# The rules import a behaviour file that does not exist.
version: 1
kind: rules
imports: [../../../behaviours/foraging.yaml, behaviours/patrol.yaml]
selector:
  initial: searching
  states:
    searching:
      rules:
        - {run: GET-ITEM}
      final: true
