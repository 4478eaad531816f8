# yaml-language-server: $schema=../../schemas/scenario.json
# A variant of ../foraging.yaml for sweep V of docs/experiments.md: its rules
# (../../rules/variants/item-camera.yaml) change the item focus metric only;
# everything else is foraging.yaml's (tests/test_variants.py keeps them equal).
# The paper's case study (section 4 of map-focus.txt): cooperative foraging in a
# 100 m^2 square indoor arena with the home area in a corner; two robots are
# needed to carry an item home. Robots start knowing neither the items nor home.
version: 1
kind: scenario
name: foraging-item-camera
rules: ../../rules/variants/item-camera.yaml   # relative to this file
seed: 1
time_limit: 1200                  # simulated seconds
dt: 0.05                          # physics step (s)

arena:
  size: [10, 10]                  # m
  home: {corner: sw, size: 2.0}   # a 2 x 2 m square in the south-west corner

items:
  count: 10
  radius: 0.1                     # m
  mass: 0.5                       # kg
  margin: 0.5                     # m from the walls (and outside home)

task:
  support_radius: 1.2             # a declared supporter must stay this close to the item (m)

focus:
  enabled: true
  strength: 1.0

radio:
  range: null                     # the whole arena
  latency: 0.05                   # s
  loss: 0.0
  bandwidth: 20                   # messages per second per robot

robot_types:
  forager:
    radius: 0.15                  # m
    mass: 5.0                     # kg
    max_speed: 0.5                # m/s
    avoidance: 0.15               # m: drives bend away from robots the range scanners see
    sensors:
      gps: {period: 0.1, noise: 0.0}
      gripper: {reach: 0.15}
      range: {count: 12, range: 1.0, period: 0.05, noise: 0.0}
      camera: {fov: 120, range: 3.0, period: 0.2, latency: 0.2}
    # How often the mind runs (s): the Selector decides and the tree ticks at
    # 10 Hz, the Map Focuser refocuses at 10 Hz too (the tree and the Selector
    # are its only readers); physics steps at 1 / dt = 20 Hz.
    control: {decide: 0.1, tick: 0.1, focus: 0.1}

team:
  size: 4
  mix: [forager]
