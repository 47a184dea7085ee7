# Second-order positions (Cummins & Rudman 1999, Lind et al. 2012; docs/isph.md §6.1): the
# step's operators on x* = x^n + dt u^n, then x^{n+1} = x^n + dt (u^n + u^{n+1}) / 2.
defaults:
  - base_predictor_corrector
  - _self_
