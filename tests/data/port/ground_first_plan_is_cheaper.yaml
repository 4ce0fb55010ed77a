# vgp generate port --seed 113 --depth 1 --width 6 --max-height 4 --in-port 11 --on-ship 2
#   --large 2 --returns 1 --retrievals 4
# The ground engine's first plan (2442 after its shortcuts) is cheaper than what the lifted
# branch and bound reaches in seconds (2658): --anytime starts from it (tests/test_cli.py).
domain: port
name: port-113
cost: travel            # travel (arm travel, mm) | relocations
cell_size: 0.1          # [m] edge of a cell
depth: 1                # bays
width: 6                # columns
max_height: 4           # tiers
relocations: free       # free | restricted
ship_at: [0, 1, 1]      # [bay, tier, column]
containers:             # name: small | large
  A: large
  B: small
  C: small
  D: small
  E: small
  F: small
  G: small
  H: small
  I: small
  J: small
  K: large
  L: small
  M: small
ship: [L, M]
bays: |                 # side views, top tier first; . is an empty cell
  # bay 1
  . . K K . .
  I . J G . .
  H . E C . .
  B F A A D .
insert:
  - L
  - M
return: [J]
retrieve: [E, H, K, C]  # in this order
