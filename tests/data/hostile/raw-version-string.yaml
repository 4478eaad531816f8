version: '1'
kind: rules
