# A CB with a single role: cooperation needs two or more.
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
    recruit: {by: leader, call: help_call}
    abort: {mate_lost: 5}
