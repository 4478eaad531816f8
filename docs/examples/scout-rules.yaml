# yaml-language-server: $schema=../../schemas/rules.json
# What the scouts of docs/examples/mixed-scenario.yaml run: they have no
# gripper, so they cannot catch items; they share out the items they see
# among themselves (the carriers, which can catch them, do not play) and
# stand by each one until a carrier comes.
version: 1
kind: rules
imports: [../../rules/focus.yaml, ../../behaviours/foraging.yaml]
conditions:
  # Teammates are observable: each robot object carries its robot type and
  # the capabilities the scenario declares for that type.
  carrier_near: "any robot where has(capabilities, 'gripper') and distance < 1.0"
selector:
  initial: scouting
  states:
    scouting:
      rules:
        - {when: carrier_near, run: Wander}
        # The game among me and the scouts I see: each free item to the scout
        # nearest it (bare names are the item's, outer.NAME the player's).
        - run: GoToItem
          choose:
            players: robot where robot_type == "scout"
            options: {type: item, where: "held_by == none"}
            utility: "-dist(x, y, outer.x, outer.y)"
        - {run: Wander}
      final: true
