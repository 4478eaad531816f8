version: 1
kind: {a: 1}
