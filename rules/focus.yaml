# yaml-language-server: $schema=../schemas/rules.json
# The focus metrics of the paper's case study (section 4.1 of map-focus.txt):
# physical objects are local by distance, intentions by relevance, and
# communications (help calls and answers) are located EveryWhere, so every
# robot considers them local.
version: 1
kind: rules
focus:
  enabled: true
  strength: 1.0
  metrics:
    # Items the robot could go to: near it, and seen recently.
    item:
      any:
        - held_item
        - all:
            - radius: {distance: 2.5, dims: 2}
            - ttl: 30
    # Other robots: near enough to matter for avoidance and support.
    robot:
      radius: {distance: 2.0, dims: 2}
    home: everywhere
    obstacle:
      radius: {distance: 1.0, dims: 2}
    # Intentions: addressed to me, about something near me, or my partner's.
    intention:
      any:
        - addressed_to_me: {broadcast: false}
        - concerns_within: {radius: 2.0}
        - concerns_partner
    # Communication@EveryWhere, until it is stale.
    communication:
      all:
        - everywhere
        - ttl: 10
