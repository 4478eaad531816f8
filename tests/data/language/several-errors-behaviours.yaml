# Several mistakes in one behaviour file: all reported at once, by line.
version: 1
kind: behaviours
imports: [../../../rules/messages.yaml]
llb:
  GoToItem:
    params: {speed: {kind: float, default: 0.4}}
    action: move_to_nearest
    with: {type: itme, speed: $speed}
  Wander:
    action: wandr
  Tell:
    action: send
    with: {message: help, to: 7}
  Grab:
    acton: catch_item
hlb:
  GET-ITEM:
    tree:
      selector:
        children:
          - GoToItem
          - Wander
  FETCH:
    tree:
      sequence:
        memory: true
        children:
          - condition: "any item where distance < 0.2 and"
          - GoToItem: {speed: slow}
          - retry: {attempts: 0, child: Grab}
cb:
  CARRY:
    roles:
      leader: {runs: GET-ITEM}
    abort: {timeout: -5}
