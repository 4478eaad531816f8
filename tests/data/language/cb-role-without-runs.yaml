# The supporter role says nothing about what it runs.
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
      supporter: {doc: follow the leader}
    protocol: {use: recruit, roles: {leader: caller, supporter: volunteer}}
    abort: {timeout: 120}
