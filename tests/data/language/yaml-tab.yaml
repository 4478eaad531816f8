# A tab in the indentation of a behaviour file.
version: 1
kind: behaviours
llb:
  Wander:
	action: wander
