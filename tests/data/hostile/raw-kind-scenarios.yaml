version: 1
kind: scenarios
