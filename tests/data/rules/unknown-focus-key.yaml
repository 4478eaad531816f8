# 'metric' for 'metrics'.
version: 1
kind: rules
focus:
  enabled: true
  metric:
    item: {radius: 1.5}
