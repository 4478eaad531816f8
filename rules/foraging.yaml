# yaml-language-server: $schema=../schemas/rules.json
# The Selector of the paper's cooperative foraging (section 4.3): a finite-state
# automaton; in each state a priority list of condition -> behaviour, winner-take-all.
version: 1
kind: rules
imports: [focus.yaml, messages.yaml, ../behaviours/foraging.yaml]

params:
  # How old (s) a help call may be for the Selector to answer it; a scenario sets
  # it with 'params: {help_call_age: 5}', a sweep with --vary params.help_call_age=...
  help_call_age: {kind: float, default: 3, min: 0, doc: "s: the oldest help call answered"}

conditions:
  holding: "me.holding != none"
  partnered: "me.partner != none"
  help_called: "any communication where kind == 'help_call' and age < $help_call_age"

selector:
  initial: searching
  states:
    searching:
      rules:
        # Answer a call only if the game among me and the idle mates I see gives
        # it to me (section 4.3: the choice considers the others' possible choices).
        - when: help_called
          run: BRING-ITEM-TO-HOME
          role: supporter
          choose:
            options: {type: communication, where: "kind == 'help_call' and age < $help_call_age"}
            utility: {closer: position}
        - {run: GET-ITEM}
      transitions:
        - {when: holding, to: carrying}
        - {when: partnered, to: supporting}
    carrying:
      rules:
        - {run: BRING-ITEM-TO-HOME, role: leader}
      transitions:
        - {when: "not holding", to: searching}
    supporting:
      rules:
        - {run: BRING-ITEM-TO-HOME, role: supporter}
      transitions:
        - {when: "not partnered", to: searching}
