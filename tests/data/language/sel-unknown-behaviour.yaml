# A rule runs 'GET-ITEMS', a typo for 'GET-ITEM'.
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
        - {run: GET-ITEMS}
      final: true
