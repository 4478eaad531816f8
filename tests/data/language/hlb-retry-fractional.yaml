# 2.5 attempts: retry counts whole attempts.
version: 1
kind: behaviours
llb:
  CatchItem:
    action: catch_item
hlb:
  GRASP:
    tree:
      retry: {attempts: 2.5, child: CatchItem}
