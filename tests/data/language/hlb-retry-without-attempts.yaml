# 'retry' must say how many attempts.
version: 1
kind: behaviours
llb:
  CatchItem:
    action: catch_item
hlb:
  GRASP:
    tree:
      retry:
        child: CatchItem
