# The dynamic Taylor-Green vortex with PS-A particle shifting and the ALE correction
# (docs/isph.md §7); not in the paper, which runs without shifting.
defaults:
  - taylor_green
  - _self_
name: taylor_green_shifted
effects:
  shifting: {U_max: "${scene.U}"}  # U_max [m/s]
