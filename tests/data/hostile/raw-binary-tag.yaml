version: 1
kind: rules
doc: !!binary aGVsbG8=
