# A CB referenced inside an HLB tree: only the Selector runs CBs.
version: 1
kind: behaviours
imports: [../../../rules/messages.yaml]
llb:
  LeadHome:
    action: move_to_home
  SupportMate:
    action: support
    with: {distance: 0.6}
cb:
  CARRY:
    roles:
      leader: {runs: LeadHome}
      supporter: {runs: SupportMate}
    recruit: {by: leader, call: help_call}
    abort: {mate_lost: 5}
hlb:
  DELIVER:
    tree:
      sequence:
        memory: true
        children:
          - action: catch_item
          - CARRY
