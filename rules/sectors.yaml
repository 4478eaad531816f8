# yaml-language-server: $schema=../schemas/rules.json
# The Selector of sector coverage (behaviours/sectors.yaml): the paper's foraging
# Selector, with SEARCH-SECTOR in place of GET-ITEM, and a focus that keeps items by
# recency rather than distance, so that an item another robot reported stays in the
# owner's focused map while it drives there.
version: 1
kind: rules
imports: [sector-messages.yaml, ../behaviours/sectors.yaml]

focus:
  enabled: true
  strength: 1.0
  metrics:
    item:
      any:
        - held_item
        - ttl: 60
    robot:
      radius: {distance: 2.0, dims: 2}
    home: everywhere
    obstacle:
      radius: {distance: 1.0, dims: 2}
    intention:
      any:
        - addressed_to_me: {broadcast: false}
        - concerns_within: {radius: 2.0}
        - concerns_partner
    communication:
      all:
        - everywhere
        - ttl: 10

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
        - when: help_called
          run: BRING-ITEM-TO-HOME
          role: supporter
          choose:
            options: {type: communication, where: "kind == 'help_call' and age < $help_call_age"}
            utility: {closer: position}
        - {run: SEARCH-SECTOR}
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
