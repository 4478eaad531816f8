# 'yes' is a YAML 1.1 boolean: the loader asks for true/false.
version: 1
kind: rules
focus:
  enabled: yes
  metrics:
    item: {radius: 1.5}
