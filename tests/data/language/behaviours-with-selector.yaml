# A 'selector' section in a behaviours file: it belongs in a rules file.
version: 1
kind: behaviours
llb:
  Wander:
    action: wander
selector:
  initial: searching
  states:
    searching:
      rules:
        - {run: Wander}
