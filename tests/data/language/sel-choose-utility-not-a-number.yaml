# A utility expression must be a number; held_by is an id.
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
            utility: "held_by"
        - {run: Wander}
      final: true
