version: 1
kind: rules
base: &b {enabled: true}
focus: {<<: *b}
