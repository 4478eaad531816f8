version: 1
kind: scenario
name: bad
rules: ../../../rules/foraging.yaml
robot_types: {forager: {}}
team: {size: 3, mix: [forager]}
faults:
  a: {kind: stop, robots: [r1, r7], at: 10, radio: send}
  b: {kind: silnce, robots: [r0], at: 3}
