# A CB referenced inside an HLB tree: only the Selector runs CBs.
version: 1
kind: behaviours
imports: [../../../behaviours/recruit.yaml]
llb:
  LeadHome:
    action: move_to_home
  SupportMate:
    action: follow_partner
    with: {distance: 0.6}
cb:
  CARRY:
    roles:
      leader: {runs: LeadHome}
      supporter: {runs: SupportMate}
    protocol: {use: recruit, roles: {leader: caller, supporter: volunteer}}
    abort: {timeout: 120}
hlb:
  DELIVER:
    tree:
      sequence:
        memory: true
        children:
          - action: catch_item
          - CARRY
