# set names a variable nobody declared.
version: 1
kind: behaviours
variables:
  target: {kind: id, default: none}
llb:
  Choose:
    action: set
    with: {var: targte, value: nearest item}
