# A type error after escaped quotes in a double-quoted YAML string: the column
# must still point at the '<' in the file.
version: 1
kind: behaviours
llb:
  CatchItem:
    action: catch_item
hlb:
  GRASP:
    tree:
      sequence:
        memory: false
        children:
          - condition: "any item where \"a\" < 3"
          - CatchItem
