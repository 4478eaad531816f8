# yaml-language-server: $schema=../../schemas/rules.json
# The shipped foraging rules (../foraging.yaml) with one change, for the item
# metric variants of docs/experiments.md (issue 16, sweep V): items are kept
# while within the camera's range (3 m, scenarios/foraging.yaml) rather than
# 2.5 m; everything else, the 30 s TTL included, is the shipped focus.
version: 1
kind: rules
imports: [../foraging.yaml]
focus:
  metrics:
    item:
      any:
        - held_item
        - all:
            - radius: {distance: 3.0, dims: 2}
            - ttl: 30
