# A distance must be a number, not a word.
version: 1
kind: rules
focus:
  metrics:
    robot:
      radius: {distance: far}
