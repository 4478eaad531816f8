# go_to aimed at a bool.
version: 1
kind: behaviours
llb:
  Join:
    action: go_to
    with: {robot: any robot where distance < 2}
