# The object types of the paper's case study (section 4), known to every rule set.
# Rule files add their own types under `types:`, or add attributes to these.
version: 1
kind: rules
types:
  robot:
    placement: point
    doc: another robot, as sensed by the camera or range scanners, or told by messages
    attributes:
      heading: float
      behaviour: str
      holding: id
      robot_type: str     # its type in the scenario (robot_types), e.g. "carrier"
      capabilities: str   # what that type has, sorted and space-separated: "camera gripper"
  item:
    placement: point
    doc: an item (puck) to bring home
    attributes:
      held_by: id
  home:
    placement: point
    doc: the home area
    attributes:
      radius: float
      busy: bool
  obstacle:
    placement: point
    doc: an obstacle
    attributes:
      radius: float
  intention:
    placement: any
    doc: another robot's declared intention - who, to whom, about which object
    attributes:
      sender: id
      addressee: id
      concerns: id
      kind: str
  communication:
    placement: everywhere
    doc: a message, located EveryWhere (Communication@EveryWhere)
    attributes:
      sender: id
      addressee: id
      concerns: id
      kind: str
      message: str
