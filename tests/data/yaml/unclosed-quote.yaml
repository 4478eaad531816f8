name: 'scout
speed: 2
