# The state 'carrying' runs nothing: it has no 'rules'.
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
      transitions:
        - {when: holding, to: carrying}
    carrying:
      transitions:
        - {when: "not holding", to: searching}
