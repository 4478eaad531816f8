# The behaviours of the paper's cooperative foraging case study (section 4,
# Fig. 2): LLBs bind one action primitive, HLBs compose LLBs, and the CB
# HOMING-WITH-PUCK is run by two robots, a leader and a supporter.
version: 1
kind: behaviours
messages:
  help_call: {doc: "I hold an item and need a mate", fields: {item: id}}
  answer_yes: {doc: "I can help you"}
  answer_no: {doc: "I cannot help you"}
  confirm: {doc: "you are my mate"}
  dismiss: {doc: "the job is done, thanks"}
  mate: {doc: "I am your mate (the pairing protocol)", fields: {call: id}}
llb:
  Wander:
    doc: move in a random direction, changing it every two seconds
    action: wander
    with: {speed: 0.3, turn_every: 2.0}
  Jitter:
    doc: slow, short random moves to get clear of a crowd
    action: wander
    with: {speed: 0.1, turn_every: 0.5}
  GoToItem:
    doc: move toward the nearest recognised item
    params: {speed: {kind: float, default: 0.4}}
    action: move_to_nearest
    with: {type: item, speed: $speed, tolerance: 0.25}
  GoToRobot:
    doc: move toward the nearest robot
    action: move_to_nearest
    with: {type: robot, tolerance: 1.0}
  GoToHome:
    doc: move toward the home area
    action: move_to_home
    with: {speed: 0.3}
  ApproachMate:
    doc: close in on the mate that called for help
    action: follow_partner
    with: {distance: 1.0, speed: 0.5}
  FollowMate:
    doc: keep close behind the mate
    action: follow_partner
    with: {distance: 0.5, speed: 0.3}
  CatchItem:
    doc: close the gripper on the item
    action: catch_item
  ReleaseItem:
    doc: open the gripper
    action: release_item
  Stop:
    doc: stop moving
    action: stop
  Pause:
    doc: stand still for a second
    action: wait
    with: {seconds: 1.0}
  CallForHelp:
    doc: broadcast a help call
    action: send
    with: {message: help_call}
  AnswerYes:
    doc: tell the caller I can help
    action: send
    with: {message: answer_yes, to: partner}
  ConfirmMate:
    doc: tell the first answering robot it is my mate
    action: send
    with: {message: confirm, to: partner}
  DismissMate:
    doc: release the mate when the item is home
    action: send
    with: {message: dismiss, to: partner}
hlb:
  SAFE-WANDER:
    doc: wander, and jitter clear when wandering fails
    tree:
      selector:
        memory: false
        children:
          - Wander
          - sequence:
              memory: true
              children: [Stop, Pause, Jitter]
  GET-ITEM:
    doc: reach the nearest item and catch it
    tree:
      sequence:
        memory: true
        children:
          - GoToItem: {speed: 0.5}
          - Stop
          - retry:
              attempts: 3
              child: CatchItem
  LEAD-HOME:
    doc: call for a mate, then carry the item home with it
    tree:
      sequence:
        memory: true
        children:
          - CallForHelp
          - timeout:
              seconds: 10
              child: Pause
          - ConfirmMate
          - parallel:
              policy: success_on_one
              children: [GoToHome, Pause]
          - ReleaseItem
          - DismissMate
cb:
  HOMING-WITH-PUCK:
    doc: two robots bring one item home together
    roles:
      leader: {runs: LEAD-HOME}
      supporter:
        runs:
          sequence:
            memory: true
            children: [AnswerYes, GoToRobot, ApproachMate, FollowMate]
    protocol:
      use: pairing
      roles: {leader: leader, supporter: supporter}
      with: {mate_lost: 5}
    abort: {timeout: 120}
    complete: "me.holding == none"
protocols:
  pairing:
    doc: the leader calls, the first to answer is its mate, until one goes silent
    conversation: call
    params: {call_timeout: 10, mate_lost: 2}
    roles:
      leader:
        initial: alone
        states:
          alone:
            transitions:
              - input: call
                do: [open, {send: {message: mate, to: broadcast}}]
                goto: calling
          calling:
            transitions:
              - message: mate
                to_me: true
                do: [join]
                goto: paired
              - after: $call_timeout
                goto: alone
          paired:
            partner: true
            transitions:
              - silence: $mate_lost
                goto: alone
      supporter:
        initial: free
        states:
          free:
            transitions:
              - message: mate
                conversation: any
                do: [join, {send: {message: mate}}]
                goto: helping
          helping:
            partner: true
            transitions:
              - silence: $mate_lost
                goto: free
