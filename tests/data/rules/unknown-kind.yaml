# A typo in the kind.
version: 1
kind: rulez
focus:
  metrics:
    item: {radius: 1.5}
