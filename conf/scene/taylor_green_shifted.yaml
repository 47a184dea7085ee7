# The dynamic Taylor-Green vortex with PS-A particle shifting and the ALE correction
# (formulation §5.5); not in the paper, which runs without shifting.
defaults:
  - taylor_green
  - _self_
name: taylor_green_shifted
effects:
  shifting: {U_max: "${scene.U}"}
