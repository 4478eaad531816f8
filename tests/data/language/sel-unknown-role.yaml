# 'helper' is not a role of BRING-ITEM-TO-HOME (leader, supporter).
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
        - {when: help_called, run: BRING-ITEM-TO-HOME, role: helper}
        - {run: GET-ITEM}
      final: true
