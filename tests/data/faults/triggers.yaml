version: 1
kind: scenario
name: bad
rules: ../../../rules/foraging.yaml
robot_types: {forager: {}}
team: {size: 3, mix: [forager]}
faults:
  f: {kind: stop, after: {event: grip, role: ledaer, delay: -1}, for: 30}
  s: {kind: silence, after: {event: start}}
  t: {kind: stop, after: {event: deliver, robot: r9, behaviour: GET-ITME}}
