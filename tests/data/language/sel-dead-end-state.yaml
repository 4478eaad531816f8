# 'carrying' has no transition and is not final: the robot would be stuck.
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
      rules:
        - {run: BRING-ITEM-TO-HOME, role: leader}
