# the Kalman history without the conditioning gate (tau = inf): r_k = prior_var ||dH||^2 / n
# everywhere, the filter as before issue #9's gate (kept for the oracle study's comparison)
defaults:
  - kalman
  - _self_
tau: .inf  # [-] no gate
