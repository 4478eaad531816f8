# 'players' filters robot objects: 'robot where ...', not a list of names.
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
            players: carriers
            options: {type: item, where: "held_by == none"}
            utility: {closer: location}
        - {run: Wander}
      final: true
