version: 1
kind: rules
focus: *nowhere
