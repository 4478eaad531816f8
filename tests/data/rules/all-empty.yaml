# 'all' of nothing.
version: 1
kind: rules
focus:
  metrics:
    communication:
      all: []
