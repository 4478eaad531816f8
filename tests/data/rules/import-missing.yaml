# The imported file does not exist.
version: 1
kind: rules
imports:
  - common/no-such-file.yaml
focus:
  metrics:
    item: {radius: 1.5}
