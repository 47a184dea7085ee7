defaults:
  - base_regularizer
  - _self_
# one (alpha, beta) per field over all particles (issue #9 candidate)
# empirical Bayes on the per-neighbour system (formulation §8.1)
name: evidence_pooled
n_iter: 30
lam_min: 0.0
lam_max: 1.0
