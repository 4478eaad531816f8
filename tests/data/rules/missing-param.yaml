# radius needs its distance; only dims is given.
version: 1
kind: rules
focus:
  metrics:
    obstacle:
      radius:
        dims: 2
