# 'inverter' decorates one child; it is given a list of two.
version: 1
kind: behaviours
llb:
  Wander:
    action: wander
  Stop:
    action: stop
hlb:
  RESTLESS:
    tree:
      inverter:
        - Wander
        - Stop
