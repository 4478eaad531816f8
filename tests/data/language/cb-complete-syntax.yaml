# The completion condition of a CB uses '=' instead of '=='.
version: 1
kind: behaviours
imports: [../../../behaviours/recruit.yaml]
llb:
  LeadHome:
    action: move_to_home
  SupportMate:
    action: follow_partner
cb:
  CARRY:
    roles:
      leader: {runs: LeadHome}
      supporter: {runs: SupportMate}
    protocol: {use: recruit, roles: {leader: caller, supporter: volunteer}}
    abort: {timeout: 120}
    complete: "me.holding = none"
