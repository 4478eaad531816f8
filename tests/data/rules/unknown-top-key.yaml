# A typo in a section name: 'focsu' for 'focus'.
version: 1
kind: rules
focsu:
  metrics:
    item: {radius: 1.5}
