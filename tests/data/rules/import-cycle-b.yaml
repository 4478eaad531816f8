# Imports import-cycle-a.yaml, which imports this file back.
version: 1
kind: rules
imports: [import-cycle-a.yaml]
focus:
  metrics:
    robot: {radius: 2.0}
