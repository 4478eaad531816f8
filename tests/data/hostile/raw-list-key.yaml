version: 1
kind: rules
? [a, b]
: c
