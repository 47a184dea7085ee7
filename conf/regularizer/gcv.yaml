defaults:
  - base_regularizer
  - _self_
# generalised cross-validation on the per-neighbour system (formulation §8.2)
name: gcv
lam_min: 1.0e-10
lam_max: 1.0
n_grid: 41
