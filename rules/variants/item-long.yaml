# yaml-language-server: $schema=../../schemas/rules.json
# The shipped foraging rules (../foraging.yaml) with one change, for the item
# metric variants of docs/experiments.md (issue 16, sweep V): items are kept
# longer and farther than the camera sees -- within 5 m and for 120 s -- so
# that focus forgets little of what was seen; everything else is the shipped focus.
version: 1
kind: rules
imports: [../foraging.yaml]
focus:
  metrics:
    item:
      any:
        - held_item
        - all:
            - radius: {distance: 5.0, dims: 2}
            - ttl: 120
