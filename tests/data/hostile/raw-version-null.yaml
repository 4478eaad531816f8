version: ~
kind: rules
