# The lower bound counted C (a retrieval on top of a return) as blocking: 1, optimum 0.
domain: port
cost: relocations
cell_size: 0.1
depth: 1
width: 2
max_height: 3
relocations: free
ship_at: [0, 1, 1]
containers: {R: small, C: small}
ship: []
bays: |
  .  .
  C  .
  R  .
return: [R]
retrieve: [C]
