# yaml-language-server: $schema=../schemas/rules.json
# The messages of sector coverage (behaviours/sectors.yaml), besides the handshake's.
version: 1
kind: rules
imports: [messages.yaml]
messages:
  claim:
    doc: this sector is mine; the lowest rank keeps a sector claimed twice
    fields: {claim: id, sector: int, rank: float}
  item_report:
    doc: I saw this item in your sector; it becomes the item in your world model
    fields: {item: id, position: point}
    becomes: {type: item, id: item, at: position}
