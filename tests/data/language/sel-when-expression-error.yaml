# An inline 'when' expression with an unknown field of me: 'me.holds'.
version: 1
kind: rules
imports: [../../../behaviours/foraging.yaml]
selector:
  initial: searching
  states:
    searching:
      rules:
        - {run: GET-ITEM}
      transitions:
        - {when: "me.holds != none", to: carrying}
    carrying:
      rules:
        - {run: BRING-ITEM-TO-HOME, role: leader}
      transitions:
        - {when: "me.holding == none", to: searching}
