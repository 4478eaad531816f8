version: 1
kind: scenario
name: bad
rules: ../../../rules/foraging.yaml
robot_types: {forager: {}}
team: {size: 3, mix: [forager]}
faults:
  l: {kind: link, at: 1}
  m: {kind: link, at: 1, loss: 1.5, duplicate: 0.2, senders: [r0, rx], robots: [r1]}
  p: {kind: partition, halves: true, groups: [[r0]], from: 5, for: 60}
  q: {kind: partition, groups: [[r0, r1], [r1]], at: 0}
  h: {kind: silence, any: 5, at: 0, raido: both}
