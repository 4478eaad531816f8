version: 1
kind: scenario
name: hostile
rules: _min-rules.yaml
seed: 1
time_limit: 10
dt: 0.05
arena: {size: [6, 6], home: {corner: sw, size: 1.5}}
items: {count: 3, radius: 0.1}
task: {support_radius: 1.2}
focus: {enabled: true, strength: 1.0}
radio: {range: null, latency: 0.05, loss: 0.0, bandwidth: 20}
robot_types:
  bot:
    radius: 0.15
    mass: 5.0
    max_speed: 0
    sensors:
      gps: {period: 0.1, noise: 0.0}
      range: {count: 8, range: 1.0, period: 0.05, noise: 0.0}
      camera: {fov: 120, range: 3.0, period: 0.2, latency: 0.2}
    control: {decide: 0.1, tick: 0.1, focus: 0.1}
team: {size: 2, mix: [bot]}
