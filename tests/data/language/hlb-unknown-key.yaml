# A typo in an HLB key: 'tre' for 'tree'.
version: 1
kind: behaviours
llb:
  Wander:
    action: wander
hlb:
  SEARCH:
    doc: wander until something shows up
    tre:
      sequence:
        memory: false
        children: [Wander]
