# One tree node mapping holding two nodes (a missing '-' before 'CatchItem').
version: 1
kind: behaviours
llb:
  GoToItem:
    params: {speed: {kind: float, default: 0.4}}
    action: move_to_nearest
    with: {type: item, speed: $speed}
  CatchItem:
    action: catch_item
hlb:
  GET-ITEM:
    tree:
      sequence:
        memory: true
        children:
          - GoToItem: {speed: 0.5}
            CatchItem:
