# A CB must say when a lost mate aborts it: 'abort' has no 'mate_lost'.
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
    recruit: {by: leader, call: help_call}
    abort: {timeout: 120}
