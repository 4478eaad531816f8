# yaml-language-server: $schema=../schemas/behaviours.json
# The recruitment handshake of BRING-ITEM-TO-HOME (section 4 of the paper), as a
# protocol: the robot holding an item calls for help, the others answer yes or no,
# the caller confirms the best yes and dismisses the others, and the supporter
# follows only "after having explicitly declared that it will give such support"
# (its first heartbeat). Every robot runs both roles side by side; the CB role
# decides which one its tree drives (leader: caller, supporter: volunteer).
#
# Safety: for any call (a conversation "<caller>/<n>"), at most one robot is ever
# committed to it -- with message loss, reordering and duplication. Only the award
# of `calling` sends a confirm, once per conversation (a new call opens a new one);
# a volunteer commits only on a confirm addressed to it, from its peer, in the
# conversation it joined. tests/test_protocols.py checks it under random faults.
# Liveness comes from impatience: every state but the initial one has a timeout.
version: 1
kind: behaviours
imports: [../rules/messages.yaml]

variables:
  concerns: {kind: id, doc: the item my calls are about}
  call_position: {kind: point, doc: where I called from (where help is needed)}
  declared: {kind: bool, default: false, doc: my confirmed mate has declared its support}
  leader_at: {kind: point, doc: where the caller I answered called from}

protocols:
  recruit:
    doc: call for a mate, choose the best yes, keep the partnership alive
    conversation: call
    params:
      answer_window: 0.5     # how long a caller collects answers before choosing
      call_timeout: 2.0      # a caller with no yes calls again (a new call); offers close
      confirm_timeout: 2.0   # a volunteer with no confirm by then is free again
      mate_lost: 2.0         # partners that hear nothing from each other part ways
      heartbeat: 0.5         # how often partners tell each other they are there
      recall_delay: 0.5      # how long a caller whose mate was lost waits to call again
    roles:
      caller:
        doc: the robot holding an item; calls, chooses one volunteer, keeps it
        initial: idle
        states:
          idle:
            transitions:
              - input: call
                do:
                  - set: {concerns: me.holding, call_position: "point(me.x, me.y)"}
                  - open
                  - send: {message: help_call, to: broadcast,
                           fields: {concerns: var.concerns, position: var.call_position}}
                goto: calling
          calling:
            bids: {accept: answer_yes, refuse: answer_no, value: utility}
            transitions:
              - after: $answer_window     # fires only with a bid: the best one is the mate
                do:
                  - award: {winner: confirm, others: dismiss, fields: {concerns: var.concerns}}
                  - set: {declared: false}
                goto: confirmed
              - after: $call_timeout      # nobody said yes: a new call, a new conversation
                do:
                  - open
                  - send: {message: help_call, to: broadcast,
                           fields: {concerns: var.concerns, position: var.call_position}}
                goto: calling
              - input: finish
                do: [{send: {message: dismiss, to: bidders}}]
                goto: idle
          confirmed:
            partner: true
            transitions:
              - message: heartbeat       # the mate's declaration of support
                from: peer
                do: [{set: {declared: true}}]
              - message: release         # the mate gave up (or was never ours)
                from: peer
                goto: backoff
              - message: answer_yes      # a late yes: free it at once
                from: other
                once: true
                do: [{send: {message: dismiss, to: sender}}]
              - silence: $mate_lost
                do: [{send: {message: release}}]
                goto: backoff
              - every: $heartbeat
                do: [{send: {message: heartbeat}}]
              - input: finish
                do: [{send: {message: release}}]
                goto: idle
          backoff:
            aborts: true                 # the leader's CB fails: its mate was lost
            transitions:
              - after: $recall_delay
                do:
                  - open
                  - send: {message: help_call, to: broadcast,
                           fields: {concerns: var.concerns, position: var.call_position}}
                goto: calling
        any:
          - input: finish
            goto: idle
      volunteer:
        doc: a robot that could support; answers calls, waits for a confirm, follows
        initial: free
        offers: {message: help_call, keep: $call_timeout}
        bid: "100 - pdist(point(me.x, me.y), msg.position)"   # closer is better
        states:
          free:
            transitions:
              - input: accept
                do:
                  - join
                  - set: {leader_at: msg.position}
                  - send: {message: answer_yes, fields: {utility: msg.bid}}
                goto: waiting
              - input: decline
                do: [join, {send: {message: answer_no}}]
                goto: free
          waiting:
            transitions:
              - message: confirm
                from: peer
                to_me: true
                goto: committed
              - message: [dismiss, release]
                from: peer
                goto: free
              - message: help_call       # the caller moved on; its dismissal was lost
                from: peer
                conversation: newer
                goto: free
              - after: $confirm_timeout  # impatience: nobody waits forever
                goto: free
          committed:
            partner: true
            transitions:
              - message: confirm         # a duplicate: news of the leader, nothing more
                from: peer
                to_me: true
              - message: release
                from: peer
                goto: free
              - message: help_call       # the leader moved on; its release was lost
                from: peer
                conversation: newer
                goto: free
              - silence: $mate_lost      # the leader went silent: back to searching
                do: [{send: {message: release}}]
                goto: free
              - every: $heartbeat        # the first at once: my declaration of support
                first: 0
                do: [{send: {message: heartbeat}}]
        any:
          - input: quit                  # give up (e.g. low battery): tell whoever waits
            do: [{send: {message: release}}]
            goto: free
          - message: confirm             # too late, or not mine: say so, so it calls again
            to_me: true
            conversation: any
            do: [{send: {message: release, to: sender, conversation: message}}]
