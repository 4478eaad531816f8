# A format version from the future.
version: 2
kind: rules
focus:
  metrics:
    item: {radius: 1.5}
