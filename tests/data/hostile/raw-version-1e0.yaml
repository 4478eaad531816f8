version: 1e0
kind: rules
