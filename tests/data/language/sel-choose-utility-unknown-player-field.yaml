# In a utility, outer.NAME is the player's: robots have x, not xx.
version: 1
kind: rules
imports: [../../../behaviours/foraging.yaml]
selector:
  initial: searching
  states:
    searching:
      rules:
        - run: GoToItem
          choose:
            players: robot where robot_type == "carrier"
            options: {type: item, where: "held_by == none"}
            utility: "-dist(x, y, outer.xx, outer.y)"
        - {run: Wander}
      final: true
