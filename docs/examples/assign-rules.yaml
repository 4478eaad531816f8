# yaml-language-server: $schema=../../schemas/rules.json
# The Selector of assign-behaviours.yaml: the worker's protocol starts FETCH by
# setting var.task, and stops it by clearing it.
version: 1
kind: rules
imports: [assign-behaviours.yaml]
selector:
  initial: working
  states:
    working:
      rules:
        - {when: "var.task == 'fetch'", run: FETCH}
        - {run: Assign}
