# A typo in the primitive of an LLB with a required parameter, which no tree
# uses yet: the file must still be checked ('move_to_neares').
version: 1
kind: behaviours
llb:
  GoToObject:
    params:
      target: {kind: type}
    action: move_to_neares
    with: {type: $target, speed: 0.4}
