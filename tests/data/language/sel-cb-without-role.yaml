# BRING-ITEM-TO-HOME is cooperative: the rule must say in which role.
version: 1
kind: rules
imports: [../../../behaviours/foraging.yaml]
conditions:
  holding: "me.holding != none"
  help_called: "any communication where kind == 'help_call' and age < 3"
selector:
  initial: searching
  states:
    searching:
      rules:
        - {when: help_called, run: BRING-ITEM-TO-HOME}
        - {run: GET-ITEM}
      final: true
