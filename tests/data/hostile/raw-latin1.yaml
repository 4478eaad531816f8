name: café
version: 1
