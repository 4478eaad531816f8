# A typo in a parallel policy: 'success_on_al'.
version: 1
kind: behaviours
llb:
  GoToHome:
    action: move_to_home
  Follow:
    action: follow_partner
hlb:
  ESCORT:
    tree:
      parallel:
        policy: success_on_al
        children: [GoToHome, Follow]
