version: 1
kind: ''
