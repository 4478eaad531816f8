# A valid heterogeneous team given member by member, items placed by hand.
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
  positions: [[3.0, 4.5], [5.0, 5.0]]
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
robot_types:
  forager:
    radius: 0.15
    max_speed: 0.5
  scout:
    radius: 0.1
    max_speed: 0.8
    sensors:
      camera: {fov: 180, range: 4.0}
team:
  members:
    - {id: leader, type: forager, position: [3.0, 3.0], heading: 0.0}
    - {id: mate, type: forager, position: [4.0, 3.0], heading: 3.14}
    - {id: eye, type: scout}
