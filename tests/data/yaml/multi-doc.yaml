name: scout
---
name: rover
