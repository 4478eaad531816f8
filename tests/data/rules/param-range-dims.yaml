# There is no fourth dimension.
version: 1
kind: rules
focus:
  metrics:
    robot:
      radius: {distance: 2.0, dims: 4}
