version: 1
kind: rules
doc: "never ends
