# A typo in the message type sent: 'help_cal' (messages.yaml declares help_call).
version: 1
kind: behaviours
imports: [../../../rules/messages.yaml]
llb:
  AskForHelp:
    action: send
    with:
      message: help_cal
      to: "*"
