speed: *fast
