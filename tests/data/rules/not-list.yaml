# 'not' takes one metric, not a list.
version: 1
kind: rules
focus:
  metrics:
    intention:
      not:
        - addressed_to_me
