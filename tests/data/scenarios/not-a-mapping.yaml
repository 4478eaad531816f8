# A list where the scenario mapping should be.
- version: 1
- kind: scenario
