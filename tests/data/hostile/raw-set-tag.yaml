version: 1
kind: rules
focus: !!set {a, b}
