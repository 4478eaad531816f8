# A field reads a parameter the behaviour does not declare.
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    params: {count: {kind: int, default: 1}}
    action: send
    with:
      message: item_report
      fields: {item: me.holding, position: "point(1, 2)", seen: $cont}
