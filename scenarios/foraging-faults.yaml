# yaml-language-server: $schema=../schemas/scenario.json
# The paper's case study (foraging.yaml) with faults (docs/authoring.md, "Faults"):
# the first leader to carry an item stops 5 s later (its gripper opens, the item
# drops where it is; its supporter must give up and go back to searching), and
# the team is cut into two halves that cannot hear each other for 60 s.
version: 1
kind: scenario
name: foraging-faults
rules: ../rules/foraging.yaml     # relative to this file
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

faults:
  leader_down:                    # --set faults.leader_down.after.delay=10
    kind: stop
    after: {event: grip, role: leader, delay: 5}   # the first leader to grip, 5 s on
  cut:                            # --set faults.cut.for=30
    kind: partition
    halves: true                  # r0, r1 | r2, r3
    from: 120
    for: 60
