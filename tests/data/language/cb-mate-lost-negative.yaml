# A negative 'mate_lost' (the protocol's parameter, given by the CB): seconds are >= 0.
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
    protocol: {use: recruit, roles: {leader: caller, supporter: volunteer}, with: {mate_lost: -5}}
    abort: {timeout: 120}
