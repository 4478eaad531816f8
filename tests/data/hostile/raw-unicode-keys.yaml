version: 1
kind: rules
föcus: {enabled: true}
