# stuck(c) at init, but a large blocker L above c in the target stack also fills the full
# neighbouring stack B: when L leaves, B gains room (and loses L), and c can go there for good
domain: port
name: neighbour-room
cost: relocations
cell_size: 0.1
depth: 2
width: 2
max_height: 3
relocations: restricted
ship_at: [0, 1, 1]
containers: {D: small, L: large, C: small, X: small, Y: small, E: large}
ship: []
bays: |
  # bay 1
  L  L
  C  Y
  D  X

  # bay 2
  .  .
  .  .
  E  E
retrieve: [D, L, E]
