# The supporter role says nothing about what it runs.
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
      supporter: {doc: follow the leader}
    recruit: {by: leader, call: help_call}
    abort: {mate_lost: 5}
