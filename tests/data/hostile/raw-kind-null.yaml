version: 1
kind: null
