# Imports a file with an error: the error is reported in the imported file.
version: 1
kind: rules
imports: [unknown-type.yaml]
focus:
  metrics:
    item: {radius: 1.5}
