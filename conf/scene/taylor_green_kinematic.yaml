defaults:
  - base_scene
  - _self_
# Kinematic surrogate (formulation §9.1.6): particles advected by the exact velocity (RK4),
# operators applied to the exact field at the particle positions. No pressure, no solver.
name: taylor_green_kinematic
dx: 0.05
U: 1.0
nu: 1.0e-3
rho: 1.0
k: 3.141592653589793
t_end: 1.0
effects:
  layout: {every_step: false}
  exact_operators: {}
  exact_advection: {}
