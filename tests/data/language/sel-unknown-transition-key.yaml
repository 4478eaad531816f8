# A transition with a key it does not take: 'priority' (transitions fire in list order).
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
        - {when: holding, to: carrying, priority: 1}
    carrying:
      rules:
        - {run: BRING-ITEM-TO-HOME, role: leader}
      transitions:
        - {when: "not holding", to: searching}
