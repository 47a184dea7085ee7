defaults:
  - base_kernel
  - _self_
name: wendland_c4
h_over_dx: 1.3
