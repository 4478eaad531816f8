# yaml-language-server: $schema=../../schemas/behaviours.json
# Bindings and memory: a robot picks the farthest free item it sees, remembers
# it in its own variable `target`, and goes to that very item -- not to whichever
# item happens to be nearest on the way -- then grasps it and counts it.
version: 1
kind: behaviours

variables:
  target: {kind: id, default: none, doc: the item I am going for}
  fetched: {kind: int, default: 0, doc: how many items I have grasped}

llb:
  ChooseTarget:
    doc: remember the farthest free item in view (none when there is none)
    action: set
    with: {var: target, value: "argmax(item where held_by == none, distance)"}
  GoToTarget:
    doc: go to the remembered item, wherever my focused map has it now
    action: move_to
    with: {target: var.target, speed: 0.5, tolerance: 0.15}
  Grasp:
    action: catch_item
  CountIt:
    action: set
    with: {var: fetched, value: "var.fetched + 1"}

hlb:
  FETCH:
    tree:
      sequence:
        memory: true
        children:
          - selector:              # keep the target once chosen
              memory: false
              children:
                - condition: "var.target != none"
                - ChooseTarget
          - condition: "var.target != none"
          - GoToTarget
          - Grasp
          - CountIt
