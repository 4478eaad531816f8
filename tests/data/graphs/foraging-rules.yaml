# The Selector of the cooperative foraging robots (section 4.3): four states,
# each with its priority list of behaviours, and the transitions between them.
version: 1
kind: rules
imports: [foraging-behaviours.yaml]
focus:
  default: everywhere
  metrics:
    item: {radius: 1.5}
    robot: {radius: 3.0}
conditions:
  holding: "me.holding != none"
  help_called: "any communication where kind == 'help_call' and sender != me.id"
  item_seen: "any item where held_by == none"
  mate_confirmed: "any communication where kind == 'confirm' and addressee == me.id"
  dismissed: "any communication where kind == 'dismiss' and addressee == me.id"
selector:
  initial: searching
  states:
    searching:
      doc: look for items, and answer help calls
      rules:
        - {when: help_called, run: HOMING-WITH-PUCK, role: supporter}
        - {when: item_seen, run: GET-ITEM}
        - {run: SAFE-WANDER}
      transitions:
        - {when: holding, to: carrying}
        - {when: mate_confirmed, to: supporting}
    carrying:
      doc: hold an item and lead a mate home
      rules:
        - {run: HOMING-WITH-PUCK, role: leader}
      transitions:
        - {when: "me.holding == none", to: resting}
    supporting:
      doc: follow the leader home
      rules:
        - {run: HOMING-WITH-PUCK, role: supporter}
      transitions:
        - {when: dismissed, to: resting}
        - {when: "any robot where distance < 0.3 and behaviour == 'LEAD-HOME'", to: resting}
    resting:
      doc: get clear of home before searching again
      rules:
        - {run: SAFE-WANDER}
      transitions:
        - {when: "me.holding == none and not any home where distance < 1.0", to: searching}
