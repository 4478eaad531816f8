version: 1
kind: rules
focus: {enabled: true}
