version: 1
focus: {enabled: true}
