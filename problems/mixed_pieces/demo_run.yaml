# The `make demo` job (`vgp run`): problems/mixed_pieces/demo.yaml's six blocks, duplicate
# letters and occupied goal cells, and someone mixing four blocks behind the arm's back while
# it carries the second one. The top camera sees it; the monitor replans.
domain: mixed_pieces
cell_size: 0.05        # metres between cell centres
arm: [0, 0]            # the arm's start cell, [row, col]
initial: |
  A . X .
  . V . A
  X . . .
  . . Y .
goal: |
  . X . A
  . . V .
  A . . X
  . Y . .
events:
  - {at_step: 6, mix: 4}   # before the 7th executed step: four blocks land in new cells
