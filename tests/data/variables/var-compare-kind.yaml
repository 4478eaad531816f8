# A number variable compared with a string.
version: 1
kind: behaviours
variables:
  reported: {kind: int, default: 0}
hlb:
  REPORT:
    tree:
      sequence:
        memory: true
        children:
          - condition: "var.reported == 'none'"
          - {action: stop}
