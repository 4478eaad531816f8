# yaml-language-server: $schema=../schemas/scenario.json
# The shipped foraging scenario (foraging.yaml) scaled to 100 robots at its density,
# as `mapfocus bench sim` scales it (mapfocus.bench.sim.scaled): the arena side
# times sqrt(N/4), N/4 x 10 items, a radio range of 10 m; home keeps its size in
# its corner. Everything else is foraging.yaml's (a test keeps the two equal).
version: 1
kind: scenario
name: foraging-100
rules: ../rules/foraging.yaml     # relative to this file
seed: 1
time_limit: 1200                  # simulated seconds
dt: 0.05                          # physics step (s)

arena:
  size: [50, 50]              # m: 10 x sqrt(N/4)
  home: {corner: sw, size: 2.0}   # a 2 x 2 m square in the south-west corner

items:
  count: 250
  radius: 0.1                     # m
  mass: 0.5                       # kg
  margin: 0.5                     # m from the walls (and outside home)

task:
  support_radius: 1.2             # a declared supporter must stay this close to the item (m)

focus:
  enabled: true
  strength: 1.0

radio:
  range: 10.0                     # m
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
    control: {decide: 0.1, tick: 0.1, focus: 0.1}

team:
  size: 100
  mix: [forager]
