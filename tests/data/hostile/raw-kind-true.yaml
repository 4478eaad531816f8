version: 1
kind: true
