# The winner's message, confirm, has no field 'item'.
version: 1
kind: behaviours
imports: [../../../rules/messages.yaml]
variables:
  asked: {kind: id, doc: what I asked about}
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
                do: [{set: {asked: me.holding}}, open, {send: {message: dismiss, to: broadcast}}]
                goto: asking
          asking:
            bids: {accept: answer_yes, refuse: answer_no, value: utility}
            transitions:
              - after: $patience
                do: [{award: {winner: confirm, others: dismiss, fields: {concerns: var.asked, item: var.asked}}}]
                goto: idle
              - after: $patience
                goto: idle
      answerer:
        initial: free
        states:
          free:
            transitions:
              - message: dismiss
                conversation: any
                do: [join, {send: {message: answer_yes, to: sender, fields: {utility: 1}}}]
llb:
  Lead:
    action: move_to_home
  Follow:
    action: follow_partner
cb:
  PAIR:
    roles:
      leader: {runs: Lead}
      supporter: {runs: Follow}
    protocol: {use: ping, roles: {leader: asker, supporter: answerer}, with: {patience: 2}}
