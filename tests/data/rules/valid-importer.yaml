# Imports valid-imported-types.yaml and uses its 'puck' type (valid).
version: 1
kind: rules
imports: [valid-imported-types.yaml]
types:
  puck:
    attributes:
      weight: float
focus:
  metrics:
    puck:
      any:
        - radius: 3.0
        - concerns_within: {radius: 1.0, attribute: carrier}
