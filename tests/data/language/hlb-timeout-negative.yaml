# A timeout of -1 seconds.
version: 1
kind: behaviours
llb:
  GoToHome:
    action: move_to_home
hlb:
  RETURN:
    tree:
      timeout:
        seconds: -1
        child: GoToHome
