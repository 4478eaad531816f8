# protocol.roles maps the supporter to 'volunter', not a role of the protocol.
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
    protocol: {use: recruit, roles: {leader: caller, supporter: volunter}}
    abort: {timeout: 120}
