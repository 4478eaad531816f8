# Bounded computation with every cost declared.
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
robot_types:
  forager:
    radius: 0.15
    mass: 5.0
    max_speed: 0.5
    sensors:
      gps: {period: 0.1, noise: 0.02}
      gripper: {reach: 0.15}
      range: {count: 12, range: 1.0, period: 0.05, noise: 0.0}
      camera: {fov: 120, range: 3.0, period: 0.2, latency: 0.2, forget: [item]}
team:
  size: 2
  mix: [forager]
compute: {rate: 2, costs: {condition: 1, object: 0.5, game_evaluation: 1, game_comparison: 0.25, message: 2, focus_object: 0}}
