# Placement is point, everywhere or any.
version: 1
kind: rules
types:
  beacon:
    placement: floating
    attributes:
      channel: int
