# A typo in the players filter: robot objects have 'robot_type'.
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
            players: robot where robot_tipe == "carrier"
            options: {type: item, where: "held_by == none"}
            utility: {closer: location}
        - {run: Wander}
      final: true
