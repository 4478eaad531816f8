# A condition reads a variable that is not declared.
version: 1
kind: behaviours
variables:
  target: {kind: id, default: none}
hlb:
  GO:
    tree:
      sequence:
        memory: true
        children:
          - condition: "var.taget != none"
          - {action: stop}
