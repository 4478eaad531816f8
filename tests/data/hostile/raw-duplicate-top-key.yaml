version: 1
kind: rules
kind: rules
