version: 1
kind: Scenario
