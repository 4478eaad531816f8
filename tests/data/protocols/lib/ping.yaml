# A protocol 'ping', valid, imported by duplicate-protocol.yaml, which declares it too.
version: 1
kind: behaviours
imports: [../../../../rules/messages.yaml]
protocols:
  ping:
    conversation: call
    params: {patience: 1.0}
    roles:
      asker:
        initial: idle
        states:
          idle:
            transitions:
              - input: ask
                do: [open, {send: {message: dismiss, to: broadcast}}]
      answerer:
        initial: free
        states:
          free:
            transitions:
              - message: dismiss
                conversation: any
