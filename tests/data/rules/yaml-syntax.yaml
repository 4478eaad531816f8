# An unclosed flow mapping.
version: 1
kind: rules
focus:
  metrics:
    item: {radius: 1.5
    robot: {radius: 2.0}
