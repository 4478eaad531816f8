# A CB with a single role: cooperation needs two or more.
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
    protocol: {use: recruit, roles: {leader: caller}}
    abort: {timeout: 120}
