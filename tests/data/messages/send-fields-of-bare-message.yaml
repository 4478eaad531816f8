# A message that declares no fields takes none.
version: 1
kind: behaviours
messages:
  ping: {doc: are you there}
llb:
  Ping:
    action: send
    with: {message: ping, fields: {who: me.id}}
