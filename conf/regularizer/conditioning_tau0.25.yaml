# the conditioning rule with a tighter target (tau = 0.25), for the oracle study
defaults:
  - conditioning
  - _self_
tau: 0.25  # [-] in units of sigma_min(H0)
