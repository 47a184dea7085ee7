# The dynamic Taylor-Green vortex with PS-A particle shifting and the ALE correction
# (docs/isph.md §7); not in the paper, which runs without shifting. The paper's scheme (fixed
# support, approximate projection): the set-up of scene=taylor_green with shifting added.
defaults:
  - base_taylor_green
  - _self_
_target_: taichi_sph2.scenes.taylor_green.TaylorGreenScene
name: taylor_green_shifted
dx: 0.05                 # [m] particle spacing (40 x 40 particles)
U: 1.0                   # [m/s]
nu: 1.0e-3               # [m^2/s]
rho: 1.0                 # [kg/m^3]
k: 3.141592653589793     # [1/m] pi
t_end: 1.0               # [s]
effects:
  layout: {}
  viscosity: {nu: "${scene.nu}"}
  pressure_projection: {rho: "${scene.rho}", rtol: 1.0e-8, maxiter: 500}  # rtol [-], maxiter [iterations]
  pressure_correction: {rho: "${scene.rho}"}
  position_update: {}
  shifting: {U_max: "${scene.U}"}  # U_max [m/s]
