# fixed ridge at lambda = 1e-6: one point of the paper's fixed-lambda sweep, so that one
# multirun over the regularizer group covers none, the lambda grid, adaptive_paper and kalman.
defaults:
  - fixed
  - _self_
lam: 1e-6  # [-] (M_i is dimensionless)
