defaults:
  - base_kernel
  - _self_
name: quintic_spline
h_over_dx: 1.0    # support 3h = 3 dx
