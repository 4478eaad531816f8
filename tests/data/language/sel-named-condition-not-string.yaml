# A named condition written as a number: conditions are expressions (strings).
version: 1
kind: rules
imports: [../../../behaviours/foraging.yaml]
conditions:
  holding: "me.holding != none"
  far_away: 10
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
      transitions:
        - {when: "not holding", to: searching}
