version: .inf
kind: rules
