# the paper's lambda with the operator prior x_bar = H0^-1 y (formulation §6.5.1, R3)
defaults:
  - adaptive_paper
  - _self_
prior: operator
