# yaml-language-server: $schema=../../schemas/scenario.json
# Heavier items: the carry rule of the scenario says that three robots must carry
# each one (the holder and two declared supporters). The shipped foraging rules
# recruit one mate per item: they validate here, but a team needs rules whose
# leader recruits two to move anything.
version: 1
kind: scenario
name: heavy
rules: ../../rules/foraging.yaml   # its imports declare the handshake's messages
seed: 3
time_limit: 600
items: {count: 4, mass: 1.5}
task:
  supporters: 2                    # declared supporters needed near the item
  support_radius: 1.0              # m from the item
  opened_by: confirm               # the holder names a supporter (call, concerns)
  declared_by: heartbeat           # the supporter's own message: from then on it counts
  ended_by: [release]              # either side's release on that call ends it
robot_types:
  forager: {}
team: {size: 6, mix: [forager]}
