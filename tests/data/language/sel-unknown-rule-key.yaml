# A typo in a rule key: 'if' for 'when'.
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
        - {if: help_called, run: BRING-ITEM-TO-HOME, role: supporter}
        - {run: GET-ITEM}
      final: true
