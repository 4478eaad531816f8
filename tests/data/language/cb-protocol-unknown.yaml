# protocol.use names 'recruti', a typo for the protocol 'recruit'.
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
    protocol: {use: recruti, roles: {leader: caller, supporter: volunteer}}
    abort: {timeout: 120}
