# The first rule has no 'when', so the second can never fire.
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
        - {run: GET-ITEM}
        - {when: help_called, run: BRING-ITEM-TO-HOME, role: supporter}
      final: true
