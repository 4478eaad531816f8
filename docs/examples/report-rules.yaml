# The rules around report-behaviours.yaml: r1 reports while it sees an item.
version: 1
kind: rules
imports: [report-behaviours.yaml]
focus: {metrics: {item: {radius: 50}, communication: everywhere}}
selector:
  initial: scouting
  states:
    scouting:
      rules:
        - {when: 'me.id == "r1" and any item', run: REPORT}
