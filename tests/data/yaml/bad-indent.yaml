robot:
  name: scout
 speed: 2
