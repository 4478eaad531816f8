# A field's expression that does not parse: located inside the string.
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    action: send
    with:
      message: item_report
      fields: {item: me.holding, position: "point(me.x, me.y", seen: 1}
