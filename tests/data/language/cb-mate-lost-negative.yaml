# A negative 'mate_lost' delay: seconds must be > 0.
version: 1
kind: behaviours
imports: [../../../rules/messages.yaml]
llb:
  LeadHome:
    action: move_to_home
  SupportMate:
    action: support
cb:
  CARRY:
    roles:
      leader: {runs: LeadHome}
      supporter: {runs: SupportMate}
    recruit: {by: leader, call: help_call}
    abort: {mate_lost: -5, timeout: 120}
