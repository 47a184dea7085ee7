# the paper's lambda with the operator prior x_bar = H0^-1 y (docs/regularizers.md §4.4)
defaults:
  - adaptive_paper
  - _self_
prior: operator
