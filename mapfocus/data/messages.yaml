# yaml-language-server: $schema=../schemas/rules.json
# The messages of the recruitment handshake (the protocol is behaviours/recruit.yaml),
# declared once: their fields, what they tell the receiver of their sender's intention
# (`intention:`, which the simulator's radio turns into the sender's intention object),
# and their part in the simulator's carry rule (`support:`). The attributes below are
# what their fields make of the communication objects they become when received.
# mapfocus/data/messages.yaml is a copy of this file, installed with the package
# (tests/test_messages_declaration.py checks that the two are identical).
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
    intention: {kind: carry, concerns: concerns}    # I will carry the item
  answer_yes:
    doc: I can come; utility says how well I fit
    fields: {call: id, utility: float}
    intention: {kind: support, concerns: addressee} # I will support the caller
  answer_no:
    fields: {call: id}
    intention: end
  confirm:
    doc: you are my mate (sent at most once per call)
    support: opens                                  # names the addressee a supporter
    fields: {call: id, concerns: id}
    intention: {kind: lead, concerns: addressee}    # I lead, with you
  dismiss:
    doc: thanks, someone else comes
    fields: {call: id}
    intention: end
  release:
    doc: the partnership is over
    support: ends
    fields: {call: id}
    intention: end
  heartbeat:
    doc: I am still with you
    support: declares                               # the supporter's declaration
    fields: {call: id}
