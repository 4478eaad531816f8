name: scout
1: one
