# An LLB must bind an action primitive; this one only has parameters.
version: 1
kind: behaviours
llb:
  GoToItem:
    doc: move toward the nearest item
    with: {type: item, speed: 0.4}
