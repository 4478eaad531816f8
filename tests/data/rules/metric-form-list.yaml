# A bare list is not a metric: 'any' or 'all' must say how to combine.
version: 1
kind: rules
focus:
  metrics:
    item:
      - radius: 1.5
      - ttl: 30
