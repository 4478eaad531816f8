# A sequence with no children.
version: 1
kind: behaviours
hlb:
  IDLE:
    doc: do nothing, for now
    tree:
      sequence:
        memory: false
        children: []
