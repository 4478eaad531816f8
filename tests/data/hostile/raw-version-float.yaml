version: 1.0
kind: rules
