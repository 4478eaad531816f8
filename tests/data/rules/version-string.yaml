# The version is a number, not the string "1".
version: "1"
kind: rules
focus:
  metrics:
    item: {radius: 1.5}
