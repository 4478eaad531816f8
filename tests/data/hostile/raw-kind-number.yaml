version: 1
kind: 42
