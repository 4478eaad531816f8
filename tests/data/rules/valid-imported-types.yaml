# A valid library of types and metrics, imported by valid-importer.yaml.
version: 1
kind: rules
types:
  puck:
    placement: point
    doc: a coloured puck
    attributes:
      colour: str
      carrier: id
focus:
  metrics:
    puck: {radius: 2.0}
    robot: {radius: {distance: 2.0, dims: 2}}
