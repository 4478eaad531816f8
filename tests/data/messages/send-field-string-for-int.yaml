# A string where the message declares an int ('seen: int').
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    action: send
    with:
      message: item_report
      fields: {item: me.holding, position: "point(1, 2)", seen: '"three"'}
