version: 1
kind: behaviour
