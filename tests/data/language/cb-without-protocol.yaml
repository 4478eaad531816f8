# A CB without 'protocol': how do its robots agree?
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
    abort: {timeout: 120}
