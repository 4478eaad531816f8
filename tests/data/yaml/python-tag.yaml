robot: !!python/object:os.system
  cmd: ls
