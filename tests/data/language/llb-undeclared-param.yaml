# '$sped' is not a declared parameter of GoToItem (it declares 'speed').
version: 1
kind: behaviours
llb:
  GoToItem:
    params: {speed: {kind: float, default: 0.4}}
    action: move_to_nearest
    with: {type: item, speed: $sped}
