# A typo in a field name: 'positon' for 'position' (so 'position' is missing too).
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    action: send
    with:
      message: item_report
      fields: {item: nearest item, positon: "point(me.x, me.y)", seen: count item}
