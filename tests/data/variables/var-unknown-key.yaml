# A misspelt key in a declaration.
version: 1
kind: behaviours
variables:
  reported: {kind: int, defualt: 0}
