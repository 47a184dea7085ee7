# @package _global_
# Fixed-lambda sweep on a log grid (one compiled kernel serves every value).
defaults:
  - override /regularizer: fixed
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      regularizer.lam: 1e-6,1e-5,1e-4,1e-3,1e-2,1e-1  # [-]
