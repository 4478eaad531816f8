version: 1
kind: rules
imports: [_min-behaviours.yaml]
focus:
  metrics:
    item: {radius: {distance: 2.0, dims: 2}}
