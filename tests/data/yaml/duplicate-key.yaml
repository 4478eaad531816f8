name: scout
speed: 1
name: rover
