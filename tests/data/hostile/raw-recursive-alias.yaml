version: 1
kind: rules
focus: &f {metrics: *f}
