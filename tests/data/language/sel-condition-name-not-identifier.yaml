# A condition name with a dash: 'help-called' is not an identifier.
version: 1
kind: rules
imports: [../../../behaviours/foraging.yaml]
conditions:
  help-called: "any communication where kind == 'help_call'"
selector:
  initial: searching
  states:
    searching:
      rules:
        - {run: GET-ITEM}
      final: true
