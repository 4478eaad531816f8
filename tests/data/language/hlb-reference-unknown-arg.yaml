# GoToItem is called with 'sped', but its parameter is 'speed'.
version: 1
kind: behaviours
llb:
  GoToItem:
    params: {speed: {kind: float, default: 0.4}}
    action: move_to_nearest
    with: {type: item, speed: $speed}
hlb:
  FETCH:
    tree:
      sequence:
        memory: true
        children:
          - GoToItem: {sped: 0.5}
          - action: catch_item
