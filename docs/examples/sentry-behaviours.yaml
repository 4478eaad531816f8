# yaml-language-server: $schema=../../schemas/behaviours.json
version: 1
kind: behaviours
llb:
  Patrol:
    doc: wander slowly
    action: wander
    with: {speed: 0.2, turn_every: 4.0}
  Approach:
    doc: go to the nearest robot I can see
    params: {speed: {kind: float, default: 0.3}}
    action: move_to_nearest
    with: {type: robot, speed: $speed, tolerance: 0.5}
  Hold:
    action: wait
    with: {seconds: 2.0}
hlb:
  GUARD:
    doc: approach an intruder if one is near, else patrol
    tree:
      selector:
        memory: false
        children:
          - sequence:
              name: intercept
              memory: true
              children:
                - condition: "any robot where distance < 3.0"
                - Approach: {speed: 0.5}
                - Hold
          - Patrol
