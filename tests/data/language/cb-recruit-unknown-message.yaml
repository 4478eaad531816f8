# recruit.call names 'help_cal', a typo for the message type 'help_call'.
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
    recruit: {by: leader, call: help_cal}
    abort: {mate_lost: 5}
