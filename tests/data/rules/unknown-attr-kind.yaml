# 'colour' is not an attribute kind (str, int, float, bool, id, point, any).
version: 1
kind: rules
types:
  puck:
    placement: point
    attributes:
      colour: colour
      weight: float
