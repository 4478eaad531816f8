# move_to aimed at a number.
version: 1
kind: behaviours
llb:
  Go:
    action: move_to
    with: {target: count item where held_by == none}
