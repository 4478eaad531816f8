# No version.
kind: rules
focus:
  metrics:
    item: {radius: 1.5}
