version: 2
kind: rules
