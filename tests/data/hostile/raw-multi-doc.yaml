version: 1
kind: rules
---
version: 1
kind: rules
