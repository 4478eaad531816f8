version: 2024-01-31
kind: rules
