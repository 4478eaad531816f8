# A typo in a composite keyword: 'sequnce'.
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
      sequnce:
        memory: true
        children: [GoToItem, CatchItem]
