version: 1
kind: rules
a: &x 1
b: &x 2
