defaults:
  - base_scene
  - _self_
# The paper's experiment (seed Table 1; formulation §9.1): dynamic ISPH on periodic [-1,1]^2,
# U=1, nu=1e-3, rho=1, dx=0.05 (1600 particles), k=pi [U4], no shifting.
name: taylor_green
dx: 0.05
U: 1.0
nu: 1.0e-3
rho: 1.0
k: 3.141592653589793
t_end: 1.0
effects:
  layout: {}
  viscosity: {nu: "${scene.nu}"}
  pressure_projection: {rho: "${scene.rho}", rtol: 1.0e-8, maxiter: 500}
  pressure_correction: {rho: "${scene.rho}"}
  position_update: {}
