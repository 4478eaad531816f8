# GoToObject has a required parameter 'target' that the reference does not give.
version: 1
kind: behaviours
llb:
  GoToObject:
    params:
      target: {kind: type}
    action: move_to_nearest
    with: {type: $target}
hlb:
  GO-HOME:
    tree:
      sequence:
        memory: true
        children:
          - GoToObject
          - action: stop
