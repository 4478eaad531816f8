version: 1
kind: !!python/object:os.system rules
