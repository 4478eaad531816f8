# A user type declared under types:, then given a metric (valid).
version: 1
kind: rules
types:
  charger:
    placement: point
    doc: a charging station
    attributes:
      owner: id
      free: {kind: bool, doc: nobody is charging}
messages:
  charge_request:
    fields: {charger: id, level: float}
focus:
  metrics:
    charger:
      any:
        - radius: {distance: 5.0, dims: 2}
        - concerns_within: {radius: 1.0, attribute: owner}
