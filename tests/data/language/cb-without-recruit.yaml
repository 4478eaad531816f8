# A CB without 'recruit': how are mates called?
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
    abort: {mate_lost: 5, timeout: 120}
