version: 1
kind: scenario
name: bad
rules: ../../../rules/foraging.yaml
robot_types: {forager: {}}
team: {size: 3, mix: [forager]}
faults:
  c: {kind: blind, robots: [r0], from: 10, to: 5, sensor: camra}
  d: {kind: stop, robots: [r0], at: 1, for: 5}
  e: {kind: stop, any: 1, at: 1, after: {event: grip}}
  g: {kind: stop}
