# dims is an int: 2 or 3.
version: 1
kind: rules
focus:
  metrics:
    robot:
      radius: {distance: 2.0, dims: 2.5}
