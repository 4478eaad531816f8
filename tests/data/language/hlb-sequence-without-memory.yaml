# A sequence must say whether it resumes a RUNNING child: 'memory' is missing.
version: 1
kind: behaviours
llb:
  GoToItem:
    action: move_to_nearest
    with: {type: item}
  CatchItem:
    action: catch_item
hlb:
  GET-ITEM:
    tree:
      sequence:
        children:
          - GoToItem
          - CatchItem
