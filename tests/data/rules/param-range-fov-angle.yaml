# A field of view opens at most 360 degrees.
version: 1
kind: rules
focus:
  metrics:
    obstacle:
      fov: {angle: 400, range: 3.0}
