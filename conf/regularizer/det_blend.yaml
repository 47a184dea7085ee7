defaults:
  - base_regularizer
  - _self_
name: det_blend
alpha: 0.1
eps: 1.0e-12
