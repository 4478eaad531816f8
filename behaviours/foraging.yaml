# yaml-language-server: $schema=../schemas/behaviours.json
# The behaviour set of the paper's cooperative foraging (section 4.4):
# 12 LLBs, the HLBs GET-ITEM and NEGOTIATE, and the CB BRING-ITEM-TO-HOME; beyond
# the paper, GiveUp (a leader nobody answers in 60 s drops its item and is free to
# help) and STAY-WITH-MATE (the leader never outruns its supporter). The robots
# agree by the recruitment protocol of recruit.yaml: the LLBs below drive its roles
# (the leader the caller, the supporter the volunteer) and name no message.
version: 1
kind: behaviours
imports: [../rules/messages.yaml, recruit.yaml]

llb:
  Wander:
    doc: randomly move in the environment
    action: wander
    with: {speed: 0.3, turn_every: 6.0}
  GoToItem:
    doc: move toward a recognised item
    params: {speed: {kind: float, default: 0.4}}
    action: move_to_nearest
    with: {type: item, speed: $speed, tolerance: 0.15}
  CatchItem:
    doc: grasp an item
    action: catch_item
  Call:
    doc: send a message requiring help to bring an item home; wait for a confirmed mate
    action: protocol_input
    with: {protocol: recruit, role: caller, input: call, until: confirmed}
  WaitForAMate:
    doc: if the call was positively answered, wait for the incoming mate
    action: protocol_wait
    with: {protocol: recruit, role: caller, state: confirmed,
           until: "var.declared and any robot where id == me.partner and distance <= 0.8"}
  GoToHome:
    doc: move toward the home area holding an item
    action: move_to_home
    with: {speed: 0.3, tolerance: 1.0}
  WaitForHomeFree:
    doc: if other robots are in the home area, wait outside
    action: wait
    with: {seconds: 0.5}
  EnterHomeArea:
    doc: enter the home area and leave the item there
    action: enter_home               # just inside: a second pair drops beside
    with: {protocol: recruit, role: caller, speed: 0.3, tolerance: 0.4, depth: 0.1}
  GiveUp:
    doc: drop the item and withdraw the call, after waiting for a mate in vain
    action: give_up
    with: {protocol: recruit, role: caller}
  AnswerYes:
    doc: positively answer a help request (when the game picks me)
    action: protocol_answer
    with: {protocol: recruit, role: volunteer, agree: true}
  AnswerNo:
    doc: negatively answer a help request
    action: protocol_answer
    with: {protocol: recruit, role: volunteer, agree: false}
  GoToMate:
    doc: reach the robot I answered, once it confirms (where it called from, out of sight)
    action: approach_peer
    with: {protocol: recruit, role: volunteer, waiting: waiting, engaged: committed,
           fallback: var.leader_at, distance: 0.5}
  Support:
    doc: move toward the home area supporting the robot that holds the item
    action: follow_peer
    with: {protocol: recruit, role: volunteer, engaged: committed, distance: 0.4, speed: 0.45}

hlb:
  GET-ITEM:
    doc: move in the environment, find an item and get it
    tree:
      selector:
        memory: false
        children:
          - sequence:
              name: catch it
              memory: false
              children:
                - condition: "any item where distance < 0.2 and held_by == none"
                - CatchItem
          - sequence:
              name: go to it
              memory: false
              children:
                - condition: "any item where held_by == none"
                - GoToItem: {speed: 0.4}
          - Wander
  NEGOTIATE:
    doc: ask for help and wait, or answer and eventually move to the mate
    params: {leading: {kind: bool, default: true}}
    tree:
      selector:
        memory: false
        children:
          - sequence:
              name: as caller
              memory: true
              children:
                - condition: "$leading"
                - Call
                - WaitForAMate
          - sequence:
              name: as volunteer
              memory: true
              children:
                - condition: "not $leading"
                - AnswerYes
                - GoToMate

  STAY-WITH-MATE:
    doc: the leader waits while its mate is not close enough to support the item
    tree:
      sequence:
        name: mate too far
        memory: false
        children:
          - condition: "not any robot where id == me.partner and distance < 0.9"
          - success_is_running: WaitForAMate   # wait until the condition above fails

cb:
  BRING-ITEM-TO-HOME:
    doc: two robots carry an item home; the leader holds it, the supporter follows
    roles:
      leader:
        complete: "me.holding == none"
        runs:
          sequence:
            memory: true
            children:
              - selector:
                  name: find a mate or give up
                  memory: true
                  children:
                    - timeout:
                        seconds: 60
                        child: {NEGOTIATE: {leading: true}}
                    - success_is_failure: GiveUp   # nobody came: be free to help the others
              - selector:
                  name: find home
                  memory: false
                  children:
                    - STAY-WITH-MATE   # two carry an item: never leave the mate behind
                    - GoToHome
                    - Wander          # the home area is not known yet: look for it
              - failure_is_success:      # after 10 s of waiting, enter anyway: no gridlock
                  retry:
                    attempts: 20
                    child:
                      selector:
                        memory: false
                        children:
                          - condition: "not any robot where id != me.partner and (any home where dist(x, y, outer.x, outer.y) < 1.0)"
                          - inverter: WaitForHomeFree
              - selector:
                  name: enter home
                  memory: false
                  children:
                    - STAY-WITH-MATE
                    - EnterHomeArea
      supporter:
        runs:
          sequence:
            memory: true
            children:
              - NEGOTIATE: {leading: false}
              - Support
    protocol:
      use: recruit
      roles: {leader: caller, supporter: volunteer}
      with: {answer_window: 1.0, call_timeout: 10, confirm_timeout: 5, mate_lost: 5,
             heartbeat: 1.25}
    abort: {timeout: 180}
