version: 1
kind: rules
1e3: thousand
