# Caserta 3-3-24 (optimum 6, min-max 7) plus a full fourth stack: a return R at the bottom
# under the last four retrievals, top first. Nothing in stack 4 ever needs to move.
domain: port
name: c24ret
cost: relocations
cell_size: 0.05
depth: 1
width: 4
max_height: 5
relocations: restricted
ship_at: [0, 1, 1]
containers: {c1: small, c2: small, c3: small, c4: small, c5: small, c6: small, c7: small, c8: small, c9: small, c10: small, c11: small, c12: small, c13: small, r: small}
ship: []
bays: |
  .  .  .  c10
  .  .  .  c11
  c9 c3 c1 c12
  c8 c7 c6 c13
  c2 c5 c4 r
retrieve: [c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13]
return: [r]
