defaults:
  - base_scene
  - _self_
# Frozen perturbed lattice on the periodic unit square, one evaluation (formulation §9.2).
name: static_disorder
n: 40
eps: 0.3
seed: 0
field: sin        # sin | quadratic
k: 6.283185307179586
t_end: 0.0
effects:
  layout: {}
  exact_operators: {}
