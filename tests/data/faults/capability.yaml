version: 1
kind: scenario
name: bad
rules: ../../../rules/foraging.yaml
robot_types: {forager: {}, scout: {sensors: {gripper: none}}}
team: {members: [{id: r0, type: forager}, {id: r1, type: scout}]}
faults:
  blind_gone: {kind: blind, robots: [r0, r1], at: 0, sensor: gripper}
