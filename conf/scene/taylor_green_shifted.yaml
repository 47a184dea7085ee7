# The dynamic Taylor-Green vortex with PS-A particle shifting and the ALE correction
# (docs/isph.md §7); not in the paper, which runs without shifting. The paper's scheme (fixed
# support, approximate projection) on scene=taylor_green's set-up: dx, U, nu, rho, k and t_end
# are the schema's (taichi_sph2/scenes/taylor_green.py, TaylorGreenConf), the same values as
# conf/scene/taylor_green.yaml. It lists the effects itself: that file is global (it chooses
# its scheme) and cannot be inherited.
defaults:
  - base_taylor_green
  - _self_
name: taylor_green_shifted
effects:
  layout: {}
  viscosity: {nu: "${scene.nu}"}
  pressure_projection: {rho: "${scene.rho}", rtol: 1.0e-8, maxiter: 500}  # rtol [-], maxiter [iterations]
  pressure_correction: {rho: "${scene.rho}"}
  position_update: {}
  shifting: {U_max: "${scene.U}"}  # U_max [m/s]
