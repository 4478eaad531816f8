kind: rules
