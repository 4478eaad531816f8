# A valid scenario that relies on every default.
version: 1
kind: scenario
name: defaults
rules: ../../../rules/foraging.yaml
robot_types:
  forager: {}
