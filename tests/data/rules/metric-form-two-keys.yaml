# Two metrics in one mapping: should be 'all: [...]' or 'any: [...]'.
version: 1
kind: rules
focus:
  metrics:
    item:
      radius: 1.5
      ttl: 30
