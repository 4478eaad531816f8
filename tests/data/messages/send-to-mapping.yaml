# 'to' is "*", partner or an expression, not a mapping.
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    action: send
    with:
      message: item_report
      to: {robot: r2}
