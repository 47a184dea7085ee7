defaults:
  - base_time
  - _self_
mode: cfl         # dt = min(c_cfl h / U, c_visc h^2 / nu), rounded to reach t_end
dt: 1.0e-3        # [s] unused in cfl mode
c_cfl: 0.25       # [-] CFL coefficient
c_visc: 0.125     # [-] viscous coefficient
