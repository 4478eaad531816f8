# The same variable declared with another kind than in the imported file.
version: 1
kind: behaviours
imports: [lib/common.yaml]
variables:
  target: {kind: str, default: none}
