# A radius cannot be negative.
version: 1
kind: rules
focus:
  metrics:
    item:
      radius: -1.5
