name: scout
sensors: [lidar, camera
speed: 2
