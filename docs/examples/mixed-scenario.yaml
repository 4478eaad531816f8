# yaml-language-server: $schema=../../schemas/scenario.json
# A team of two robot types: carriers, which run the paper's foraging rules,
# and scouts, which have no gripper and run docs/examples/scout-rules.yaml.
version: 1
kind: scenario
name: mixed
rules: ../../rules/foraging.yaml   # the carriers' (every type without rules of its own)
seed: 3
time_limit: 300
arena: {size: [8, 8], home: {corner: sw, size: 1.5}}
items: {count: 4}
robot_types:
  carrier: {}
  scout:
    max_speed: 0.6
    rules: scout-rules.yaml
    sensors:
      gripper: none                # no gripper: catch_item would be a validate error
team: {size: 4, mix: [carrier, carrier, scout, scout]}
