# A typo in an object type: 'itme' for 'item'.
version: 1
kind: rules
focus:
  metrics:
    itme:
      radius: 1.5
    robot:
      radius: 2.0
