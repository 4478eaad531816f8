version: 1
kind: rule
