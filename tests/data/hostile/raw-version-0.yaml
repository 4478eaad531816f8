version: 0
kind: rules
