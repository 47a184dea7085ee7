defaults:
  - base_regularizer
  - _self_
# empirical Bayes on the per-neighbour system (formulation §8.1)
name: evidence
n_iter: 30
lam_min: 0.0
lam_max: 1.0
