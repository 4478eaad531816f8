# A typo in a parameter name: 'distanse' for 'distance'.
version: 1
kind: rules
focus:
  metrics:
    robot:
      radius: {distanse: 2.0, dims: 2}
