defaults:
  - base_neighbors
  - _self_
capacity: null      # [neighbours per particle] first step's list capacity; null: 64 in 2D,
                    # 192 in 3D (docs/operators.md §3.3).
                    # With on_overflow=grow it then follows 1.25x the largest count.
on_overflow: grow   # grow | error (never truncated silently)
lam_A: 0.0          # [-] ridge on A_i (docs/operators.md §4.2), off by default
