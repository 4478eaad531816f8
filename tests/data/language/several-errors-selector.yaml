# Several mistakes in one selector: all reported at once, by line.
version: 1
kind: rules
imports: [../../../behaviours/foraging.yaml]
conditions:
  holding: "me.holding != none"
  near_home: "any home where distance < 1.0 <"
  2fast: "me.x > 3"
selector:
  initial: searching
  states:
    searching:
      rules:
        - {when: help_caled, run: BRING-ITEM-TO-HOME, role: supporter}
        - {run: GET-ITM}
        - {run: NEGOTIATE, role: leader}
      transitions:
        - {when: holding, to: carying}
        - {when: near_home}
    carrying:
      rule:
        - {run: BRING-ITEM-TO-HOME}
