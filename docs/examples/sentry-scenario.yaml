# yaml-language-server: $schema=../../schemas/scenario.json
# Two sentries and a faster scout in a small arena, running the sentry rules.
version: 1
kind: scenario
name: sentry
rules: sentry-rules.yaml           # relative to this file
seed: 7
time_limit: 120                    # simulated seconds
arena:
  size: [6, 4]                     # m; the origin is the south-west corner
  home: {corner: ne, size: 1.0}
items:
  positions: [[2.0, 2.0], [4.0, 1.0]]   # no count: it is their number
radio: {range: 5.0, loss: 0.1}
robot_types:
  sentry:
    radius: 0.15
    max_speed: 0.4
  scout:
    radius: 0.1
    max_speed: 0.8
    sensors:
      camera: {fov: 180, range: 4.0, forget: [item, robot]}
team:
  members:
    - {id: west, type: sentry, position: [1.0, 2.0], heading: 0.0}
    - {id: east, type: sentry, position: [5.0, 2.0], heading: 3.14159}
    - {id: eye, type: scout}                  # pose drawn from the seed
