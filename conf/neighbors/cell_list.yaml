defaults:
  - base_neighbors
  - _self_
capacity: null      # null: 64 in 2D, 192 in 3D (formulation §1.3)
on_overflow: grow   # grow | error (never truncated silently)
lam_A: 0.0          # ridge on A_i (formulation §6.5.4), off by default
