# The conversation field 'talk' is missing from the message 'shout' (lib/talk.yaml).
version: 1
kind: behaviours
imports: [lib/talk.yaml]
variables:
  asked: {kind: id, doc: what I asked about}
protocols:
  ping:
    conversation: talk
    params: {patience: 1.0}
    roles:
      asker:
        initial: idle
        states:
          idle:
            transitions:
              - input: ask
                do: [{set: {asked: me.holding}}, open, {send: {message: shout, to: broadcast}}]
                goto: asking
          asking:
            transitions:
              - message: reply
                from: peer
                goto: idle
              - after: $patience
                goto: idle
      answerer:
        initial: free
        states:
          free:
            transitions:
              - message: shout
                conversation: any
                do: [join, {send: {message: reply, to: sender}}]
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
