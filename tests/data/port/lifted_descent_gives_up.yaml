# vgp generate port --seed 20 --depth 1 --width 5 --max-height 3 --in-port 7 --on-ship 2
#   --large 2 --returns 2 --retrievals 3 --restricted
# The lifted descent finds no action here; the ground search plans (tests/test_cli.py).
domain: port
name: port-20
cost: travel            # travel (arm travel, mm) | relocations
cell_size: 0.1          # [m] edge of a cell
depth: 1                # bays
width: 5                # columns
max_height: 3           # tiers
relocations: restricted # free | restricted
ship_at: [0, 1, 1]      # [bay, tier, column]
containers:             # name: small | large
  A: small
  B: small
  C: large
  D: small
  E: large
  F: small
  G: small
  H: small
  I: small
ship: [H, I]
bays: |                 # side views, top tier first; . is an empty cell
  # bay 1
  G . . F .
  D . . E E
  A . B C C
insert:
  - H
  - I
return: [A, B]
retrieve: [C, D, E]     # in this order
