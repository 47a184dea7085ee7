defaults:
  - base_regularizer
  - _self_
name: tsvd
kappa_ratio: 10.0  # [-] kappa_max = kappa_ratio * kappa(H0)
