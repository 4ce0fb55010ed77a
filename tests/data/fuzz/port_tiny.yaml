# vgp generate port, seed 1: depth=1 width=3 max_height=2 in_port=3 on_ship=1 large=1 returns=1 retrievals=1 cost=travel cell_size=0.1 restricted=False
domain: port
name: port-1
cost: travel            # travel (arm travel, mm) | relocations
cell_size: 0.1          # [m] edge of a cell
depth: 1                # bays
width: 3                # columns
max_height: 2           # tiers
relocations: free       # free | restricted
ship_at: [0, 1, 1]      # [bay, tier, column]
containers:             # name: small | large
  A: small
  B: large
  C: small
  D: small
ship: [D]
bays: |                 # side views, top tier first; . is an empty cell
  # bay 1
  . C .
  B B A
insert:
  - D
return: [A]
retrieve: [B]           # in this order
