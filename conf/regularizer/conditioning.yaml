defaults:
  - base_regularizer
  - _self_
# lambda from sigma_min(M_i) relative to the lattice (issue #9 candidate)
name: conditioning
tau: 0.5
gamma: identity
prior: operator
