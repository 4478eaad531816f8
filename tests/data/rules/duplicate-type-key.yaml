# 'item' is given a metric twice; the second would silently win.
version: 1
kind: rules
focus:
  metrics:
    item: {radius: 1.5}
    robot: {radius: 2.0}
    item: {radius: 3.0}
