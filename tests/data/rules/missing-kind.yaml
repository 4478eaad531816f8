# No kind.
version: 1
focus:
  metrics:
    item: {radius: 1.5}
