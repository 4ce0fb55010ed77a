# restricted: C blocks D and counts as "stuck" (no other stack with room suits it), but the
# full stack 2 empties its top: R returns, and C goes there once
domain: port
cost: relocations
cell_size: 0.1
depth: 1
width: 3
max_height: 3
relocations: restricted
ship_at: [0, 1, 1]
containers: {C: small, D: small, E: small, R: small, Y: small, Z: small}
ship: []
bays: |
  .  R  .
  C  Y  .
  D  Z  E
retrieve: [D, E, C, Y, Z]
return: [R]
