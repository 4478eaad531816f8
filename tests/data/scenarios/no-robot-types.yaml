# An empty robot type mapping.
version: 1
kind: scenario
name: small-foraging
rules: ../../../rules/foraging.yaml
seed: 3
time_limit: 300
dt: 0.05
arena:
  size: [6, 6]
  home: {corner: sw, size: 1.5}
items:
  count: 4
  radius: 0.1
  mass: 0.5
  margin: 0.5
task:
  support_radius: 1.0
focus:
  enabled: true
  strength: 1.0
radio:
  range: 5.0
  latency: 0.05
  loss: 0.1
  bandwidth: 20
robot_types: {}
team:
  size: 2
