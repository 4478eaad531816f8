base: &base {speed: 1}
rover:
  <<: *base
  name: rover
