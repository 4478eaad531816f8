version: 1
kind: !rules rules
