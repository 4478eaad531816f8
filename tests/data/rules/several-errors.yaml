# Mistakes in every section: all must be reported at once, by line.
version: 1
kind: rules
imports: [7]
types:
  puck:
    placement: floating
    attributes:
      colour: colour
messages:
  help_call:
    fields: {item: id, urgency: urgent}
focus:
  enabled: true
  strength: 2
  metrics:
    puck: {radus: 1.5}
    itme: {radius: 1.5}
    robot: {radius: {distance: -2.0, dims: 4}}
    intention:
      any:
        - addressed_to_me: {attribute: adressee}
        - concerns_within: {}
  speed: 3
colours: [red]
