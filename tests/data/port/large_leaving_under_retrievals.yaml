# Caserta 3-3-24 (optimum 6, min-max 7) on a row of late retrievals (z*), then a gadget in
# bay 2: D is next after c9; L (large, over D's stack A and the full stack B; the third stack is full too) and C stand on
# D. When D's turn comes, port.rules' stuck(C) holds (no stack with room where C, staying,
# blocks nobody), but once L leaves, B has room and C goes there for good: the gadget costs 2
# moves, the bound says 3.
domain: port
name: c24-gadget
cost: relocations
cell_size: 0.05
depth: 2
width: 3
max_height: 6
relocations: restricted
ship_at: [0, 1, 1]
containers: {c1: small, c2: small, c3: small, c4: small, c5: small, c6: small, c7: small, c8: small, c9: small, z1: small, z2: small, z3: small, g1: small, g2: small, g3: small, g4: small, g5: small, g6: small, d: small, l: large, c: small, s1: small, s2: small, s3: small, x1: small, x2: small, x3: small, x4: small, x5: small}
ship: []
bays: |
  # bay 1
  .  .  .
  .  .  .
  c9 c3 c1
  c8 c7 c6
  c2 c5 c4
  z1 z2 z3

  # bay 2
  l  l  g6
  c  x5 g5
  d  x4 g4
  s3 x3 g3
  s2 x2 g2
  s1 x1 g1
retrieve: [c1, c2, c3, c4, c5, c6, c7, c8, c9, d, l, z1, z2, z3]
