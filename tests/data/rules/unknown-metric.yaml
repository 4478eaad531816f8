# A typo in a metric name: 'radus' for 'radius'.
version: 1
kind: rules
focus:
  metrics:
    item:
      radus: 1.5
    communication: everywhere
