# A fallback (selector) without 'memory'.
version: 1
kind: behaviours
llb:
  GoToItem:
    action: move_to_nearest
    with: {type: item}
  Wander:
    action: wander
hlb:
  SEARCH:
    tree:
      fallback:
        name: search
        children:
          - GoToItem
          - Wander
