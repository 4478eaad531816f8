# Imports import-cycle-b.yaml, which imports this file back.
version: 1
kind: rules
imports: [import-cycle-b.yaml]
focus:
  metrics:
    item: {radius: 1.5}
