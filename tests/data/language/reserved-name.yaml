# 'retry' is a keyword of the tree language, not a behaviour name.
version: 1
kind: behaviours
llb:
  retry:
    action: catch_item
