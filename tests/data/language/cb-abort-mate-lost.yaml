# 'abort: {mate_lost}' is gone: a lost mate is the protocol's silence: transition.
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
    abort: {mate_lost: 5, timeout: 120}
