# Focus strength is in [0, 1].
version: 1
kind: rules
focus:
  strength: 1.5
  metrics:
    item: {radius: 1.5}
