# A robot id is a string of the expression language: '"r2"', not r2 (a bare name).
version: 1
kind: behaviours
imports: [lib/reports.yaml]
llb:
  Report:
    action: send
    with: {message: item_report, to: r2}
