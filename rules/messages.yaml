# yaml-language-server: $schema=../schemas/rules.json
# The messages of the recruitment handshake (mapfocus.protocol), and the
# attributes they give the communication objects they become when received.
version: 1
kind: rules
types:
  communication:
    attributes:
      call: id          # the call id "<caller>/<n>"
      utility: float    # how well a volunteer fits (answer_yes)
      position: point   # where help is needed (help_call)
messages:
  help_call:
    doc: I hold an item and need a mate to carry it home
    fields: {call: id, concerns: id, position: point}
  answer_yes:
    doc: I can come; utility says how well I fit
    fields: {call: id, utility: float}
  answer_no:
    fields: {call: id}
  confirm:
    doc: you are my mate (sent at most once per call)
    fields: {call: id, concerns: id}
  dismiss:
    doc: thanks, someone else comes
    fields: {call: id}
  release:
    doc: the partnership is over
    fields: {call: id}
  heartbeat:
    doc: I am still with you
    fields: {call: id}
