defaults:
  - base_kernel
  - _self_
name: cubic_spline
h_over_dx: 1.2
