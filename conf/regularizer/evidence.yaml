defaults:
  - base_regularizer
  - _self_
# empirical Bayes on the per-neighbour system (docs/regularizers.md §8)
name: evidence
n_iter: 30      # [iterations] of the fixed point
lam_min: 0.0    # [-] clamp of lambda
lam_max: 1.0    # [-]
