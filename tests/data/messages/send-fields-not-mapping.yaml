# 'fields' is a mapping of field names to expressions, not a list.
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    action: send
    with:
      message: item_report
      fields: [me.holding, "point(1, 2)", 1]
