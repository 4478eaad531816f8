# yaml-language-server: $schema=../../schemas/rules.json
# Messages are located EveryWhere: keep those from robots near me by the
# distance to their sender, never by a radius on the message itself.
version: 1
kind: rules
imports: [../../rules/focus.yaml]
focus:
  metrics:
    communication:
      any:
        - addressed_to_me
        - concerns_within: {radius: 3.0, attribute: sender}
