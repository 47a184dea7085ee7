defaults:
  - base_time
  - _self_
mode: fixed
dt: 1.0e-3        # the TG default (formulation §5.4, U4)
c_cfl: 0.25
c_visc: 0.125
