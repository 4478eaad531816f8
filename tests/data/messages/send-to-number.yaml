# 'to' must give a robot id: a count is a number.
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    action: send
    with:
      message: item_report
      to: count robot
      fields: {item: me.holding, position: "point(1, 2)", seen: 1}
