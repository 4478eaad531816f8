# A field of the wrong type: the position is a number, not a point.
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    action: send
    with:
      message: item_report
      fields: {item: nearest item, position: min_distance item, seen: count item}
