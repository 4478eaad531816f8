# The fields given leave out one the message declares.
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    action: send
    with:
      message: item_report
      to: partner
      fields:
        item: nearest item
        position: point(me.x, me.y)
