version: 1
kind: rules
1: one
