# An inline action with a typo in its primitive: 'wiat'.
version: 1
kind: behaviours
llb:
  GoToHome:
    action: move_to_home
hlb:
  RETURN:
    tree:
      sequence:
        memory: true
        children:
          - action: wiat
            with: {seconds: 1.0}
          - GoToHome
