# A field's value is an expression (a string, number or boolean), not a list.
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    action: send
    with:
      message: item_report
      fields: {item: me.holding, position: [1, 2], seen: 1}
