# Items have no 'target' attribute (only held_by).
version: 1
kind: rules
focus:
  metrics:
    item:
      concerns_within: {radius: 2.0, attribute: target}
