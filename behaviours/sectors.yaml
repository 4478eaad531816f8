# yaml-language-server: $schema=../schemas/behaviours.json
# Sector coverage, a coordination design in YAML alone: each robot claims a quarter
# of the arena by broadcast (the `sectors` protocol below settles conflicts: the
# lowest rank keeps a sector, the other moves on to the next), searches its own
# sector, and reports an item it sees in another robot's sector to that robot
# (item_report becomes the item in the owner's world model); the owner fetches it
# with a mate, by the recruitment protocol of the paper's foraging (recruit.yaml).
# Sectors of the 10 x 10 m arena: 0 south-west (home), 1 south-east, 2 north-west,
# 3 north-east; the sector of a point (x, y) is floor(x / 5) + 2 * floor(y / 5).
version: 1
kind: behaviours
imports: [../rules/sector-messages.yaml, foraging.yaml]

variables:
  sector: {kind: int, doc: the sector I claim (none before my first claim)}
  rank: {kind: float, doc: my rank in claims (lower keeps a sector)}
  tries: {kind: int, default: 0, doc: sectors I lost; after four I stop claiming and just help}
  reported_at: {kind: float, default: -100.0, doc: when I last reported an item}
  spotted: {kind: id, doc: the item in another robot's sector I report}
  spotted_sector: {kind: int, doc: its sector}

protocols:
  sectors:
    doc: claim a sector by broadcast; the lowest rank keeps it
    conversation: claim
    always: true             # an owner answers claims even while it carries an item
    params:
      patience: 1.5          # s without a better claim: the sector is mine
      refresh: 2.0           # s between an owner's repeated claims (late robots hear them)
    roles:
      claimer:
        initial: unclaimed
        states:
          unclaimed:
            transitions:
              - input: claim
                when: "var.tries < 4"     # more robots than sectors: the last ones only help
                do:
                  - set: {rank: "me.x + 10 * me.y"}   # distinct start places: distinct ranks
                  - open
                  - send: {message: claim, to: broadcast,
                           fields: {sector: var.sector, rank: var.rank}}
                goto: claiming
          claiming:
            transitions:
              - message: claim          # a better claim to my sector: take the next one
                conversation: any
                when: "msg.sector == var.sector and msg.rank < var.rank"
                do: [{set: {sector: "var.sector + 1 - 4 * floor((var.sector + 1) / 4)",
                            tries: "var.tries + 1"}}]
                goto: unclaimed
              - message: claim          # a worse claim to my sector: say at once I claim it
                conversation: any
                when: "msg.sector == var.sector and msg.rank > var.rank"
                do: [{send: {message: claim, to: sender,
                             fields: {sector: var.sector, rank: var.rank}}}]
              - after: $patience
                goto: owner
          owner:
            transitions:
              - message: claim
                conversation: any
                when: "msg.sector == var.sector and msg.rank < var.rank"
                do: [{set: {sector: "var.sector + 1 - 4 * floor((var.sector + 1) / 4)",
                            tries: "var.tries + 1"}}]
                goto: unclaimed
              - message: claim          # a worse claim to my sector: say at once it is mine
                conversation: any
                when: "msg.sector == var.sector and msg.rank > var.rank"
                do: [{send: {message: claim, to: sender,
                             fields: {sector: var.sector, rank: var.rank}}}]
              - every: $refresh
                do: [{send: {message: claim, to: broadcast,
                             fields: {sector: var.sector, rank: var.rank}}}]

llb:
  PickSector:
    doc: the sector I start in is the one I claim first
    action: set
    with: {var: sector, value: "floor(me.x / 5) + 2 * floor(me.y / 5)"}
  Claim:
    doc: claim my sector (only when I hold none)
    action: protocol_input
    with: {protocol: sectors, role: claimer, input: claim, stop: false}
  GoToMySector:
    doc: go back to the middle of my sector
    action: move_to
    with:
      target: "point(2.5 + 5 * (var.sector - 2 * floor(var.sector / 2)), 2.5 + 5 * floor(var.sector / 2))"
      speed: 0.4
      tolerance: 1.0
  GoToMyItem:
    doc: go to the nearest free item in my sector
    action: move_to
    with:
      target: "nearest item where held_by == none and floor(x / 5) + 2 * floor(y / 5) == var.sector"
      speed: 0.4
      tolerance: 0.15
  Spot:
    doc: remember the free item in another robot's sector that I am about to report
    action: set
    with:
      var: spotted
      value: "nearest item where held_by == none and floor(x / 5) + 2 * floor(y / 5) != var.sector"
  SpotSector:
    action: set
    with:
      var: spotted_sector
      value: "floor(nearest(item where id == var.spotted).x / 5) + 2 * floor(nearest(item where id == var.spotted).y / 5)"
  Report:
    doc: tell the owner of that sector (the sender of its latest claim) where the item is
    action: send
    with:
      message: item_report
      to: "argmin(communication where kind == 'claim' and sector == var.spotted_sector, age).sender"
      fields: {item: var.spotted, position: "nearest(item where id == var.spotted).at"}
  Reported:
    action: set
    with: {var: reported_at, value: me.time}

hlb:
  CLAIM-SECTOR:
    doc: hold a sector (claiming the one I start in, or the next when it is taken)
    tree:
      failure_is_success:
        sequence:
          memory: false
          children:
            - selector:
                memory: false
                children:
                  - condition: "var.sector != none"
                  - PickSector
            - Claim
  SEARCH-SECTOR:
    doc: claim a sector, search it, fetch its items, and report the others' items
    tree:
      sequence:
        memory: false
        children:
          - CLAIM-SECTOR
          - selector:
              memory: false
              children:
                - sequence:
                    name: catch it
                    memory: false
                    children:
                      - condition: "any item where distance < 0.2 and held_by == none and floor(x / 5) + 2 * floor(y / 5) == var.sector"
                      - CatchItem
                - sequence:
                    name: report it
                    memory: false
                    children:
                      - condition: "me.time - var.reported_at > 3 and any item where held_by == none and floor(x / 5) + 2 * floor(y / 5) != var.sector"
                      - Spot
                      - SpotSector
                      - Reported
                      - failure_is_success: Report   # no owner heard yet: try again later
                      - success_is_failure: Wander   # and keep searching this tick
                - sequence:
                    name: go to it
                    memory: false
                    children:
                      - condition: "any item where held_by == none and floor(x / 5) + 2 * floor(y / 5) == var.sector"
                      - GoToMyItem
                - sequence:
                    name: back to my sector
                    memory: false
                    children:
                      - condition: "var.sector != none and floor(me.x / 5) + 2 * floor(me.y / 5) != var.sector"
                      - GoToMySector
                - Wander
