# Messages with fields (docs/authoring.md, "Messages with fields"): a scout
# tells a teammate of the item nearest to it; the teammate's World Modeler
# puts that item into its own world model, where the scout saw it.
version: 1
kind: behaviours
messages:
  item_report:
    doc: I saw this item there
    fields: {item: id, position: point, seen: int}
    becomes: {type: item, id: item, at: position}   # upsert the item at that point
llb:
  REPORT:
    doc: tell r2 of the item beside me, where I am, and how many items I see
    action: send
    with:
      message: item_report
      to: '"r2"'                       # an id expression: "*", partner, me.partner, var.x ...
      fields:                          # expressions, evaluated on my focused map
        item: nearest item
        position: point(me.x, me.y)     # where I am: beside it
        seen: count item
